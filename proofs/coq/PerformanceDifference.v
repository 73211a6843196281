(** * PerformanceDifference: the discounted performance difference lemma
    (proofs/performance_difference.md, discounted form; Kakade & Langford 2002, Lemma 6.1)

    For stochastic policies pi, pi' with values V^pi, V^pi' (fixed points of T_pi, T_pi' for
    the reward r) and the advantage A^pi(s,a) = Q^pi(s,a) - V^pi(s), the difference
    V^pi' - V^pi is the value of pi' for the reward A^pi:
        V^pi' - V^pi = (I - g P_pi')^(-1) Abar,   Abar(s) = sum_a pi'(a|s) A^pi(s,a).
    Weighting by a start distribution rho gives J(pi') - J(pi) = rho . V^pi'_(A^pi), which is
    sum_(s,a) x^pi'(s,a) A^pi(s,a) with x^pi' = rho^T (I - g P_pi')^(-1) the discounted
    occupancy (the occupancy-measure reading itself is not formalised here). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section PDL.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Variables pi pi' : nat -> nat -> R.
Hypothesis pi_pol : policy N A pi.
Hypothesis pi'_pol : policy N A pi'.
Variables Vpi Vpi' : vec.
Hypothesis Vpi_fixed : fixed_point N (Tpi N A P r g pi) Vpi.
Hypothesis Vpi'_fixed : fixed_point N (Tpi N A P r g pi') Vpi'.

(** The advantage of pi: [A^pi(s,a) = Q^pi(s,a) - V^pi(s)]. *)
Definition adv (s a : nat) : R := Q N P r g Vpi s a - Vpi s.

(** [V^pi' - V^pi] is a fixed point of [T_pi'] for the reward [A^pi]. *)
Theorem pdl_fixed_point : fixed_point N (Tpi N A P adv g pi') (vsub Vpi' Vpi).
Proof.
  intros s Hs. unfold vsub at 2. rewrite <- (Vpi'_fixed s Hs).
  destruct (pi'_pol s Hs) as [_ H1].
  unfold Tpi, Q, adv, vsub.
  rewrite (bsum_ext (A s) _ (fun a => pi' s a * (r s a + g * bsum N (fun s' => P s a s' * Vpi' s')) - pi' s a * Vpi s)).
  - rewrite bsum_minus, bsum_scal_r, H1. unfold Q. ring.
  - intros a Ha. unfold Q.
    rewrite (bsum_ext N (fun s' => P s a s' * (Vpi' s' - Vpi s')) (fun s' => P s a s' * Vpi' s' - P s a s' * Vpi s'))
      by (intros; ring).
    rewrite bsum_minus. ring.
Qed.

(** ** The discounted performance difference lemma: for every start distribution [rho],
    [J(pi') - J(pi) = sum_s rho(s) W(s)] where [W] is THE value of pi' for the reward A^pi
    (any fixed point of that operator: it is unique). *)
Theorem performance_difference_discounted : forall (rho W : vec),
  fixed_point N (Tpi N A P adv g pi') W ->
  bsum N (fun s => rho s * Vpi' s) - bsum N (fun s => rho s * Vpi s) = bsum N (fun s => rho s * W s).
Proof.
  intros rho W HW.
  assert (Hu : veq N W (vsub Vpi' Vpi)).
  { apply (fixed_point_unique N g g_range (Tpi N A P adv g pi')).
    - exact (Tpi_contraction N A P adv g g_range P_nonneg P_row_sum pi' pi'_pol).
    - exact HW.
    - exact pdl_fixed_point. }
  rewrite <- bsum_minus. apply bsum_ext. intros s Hs. rewrite (Hu s Hs). unfold vsub. ring.
Qed.

(** With pi' = pi the advantage averages to zero: [sum_a pi(a|s) A^pi(s,a) = 0]. *)
Theorem advantage_mean_zero : forall s, (s <= N)%nat -> bsum (A s) (fun a => pi s a * adv s a) = 0.
Proof.
  intros s Hs. destruct (pi_pol s Hs) as [_ H1]. unfold adv.
  rewrite (bsum_ext (A s) _ (fun a => pi s a * Q N P r g Vpi s a - pi s a * Vpi s)) by (intros; ring).
  rewrite bsum_minus, bsum_scal_r, H1.
  change (bsum (A s) (fun a => pi s a * Q N P r g Vpi s a)) with (Tpi N A P r g pi Vpi s).
  rewrite (Vpi_fixed s Hs). ring.
Qed.
End PDL.
