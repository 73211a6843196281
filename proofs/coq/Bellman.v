(** * Bellman: the Bellman operators of a finite MDP (proofs/bellman_contraction.md)

    States [0..N], actions of state [s]: [0..A s] (any finite, non-empty action sets),
    transition probabilities [P s a s'] (non-negative, each row summing to 1 over [0..N]),
    rewards [r s a], discount [g] in [0,1).  As in docs/theory.md §0:
      Q_V(s,a)   = r(s,a) + g sum_s' P(s'|s,a) V(s')
      (T V)(s)   = max_a Q_V(s,a)
      (T_pi V)(s) = sum_a pi(a|s) Q_V(s,a)           (stochastic policy pi)
      (T_d V)(s) = Q_V(s, d s)                       (deterministic policy d)
    The crate stores P as sparse rows; a missing entry is a zero here. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators.
Open Scope R_scope.

Section MDP.
Variable N : nat.                      (** states 0..N *)
Variable A : nat -> nat.               (** actions of state s: 0..A s *)
Variable P : nat -> nat -> nat -> R.   (** P s a s' = P(s'|s,a) *)
Variable r : nat -> nat -> R.          (** r s a *)
Variable g : R.                        (** discount *)
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Definition Q (V : vec) (s a : nat) : R := r s a + g * bsum N (fun s' => P s a s' * V s').
Definition T (V : vec) : vec := fun s => bmax (A s) (Q V s).
Definition Tpi (pi : nat -> nat -> R) (V : vec) : vec := fun s => bsum (A s) (fun a => pi s a * Q V s a).
Definition Td (d : nat -> nat) (V : vec) : vec := fun s => Q V s (d s).

(** A stochastic policy: [pi s a >= 0] and [sum_a pi s a = 1] at every state. *)
Definition policy (pi : nat -> nat -> R) :=
  forall s, (s <= N)%nat -> (forall a, (a <= A s)%nat -> 0 <= pi s a) /\ bsum (A s) (pi s) = 1.
(** A deterministic policy picks an available action at every state. *)
Definition det_policy (d : nat -> nat) := forall s, (s <= N)%nat -> (d s <= A s)%nat.
(** [d] is greedy with respect to [V]: [T_d V = T V] (any tie-break). *)
Definition greedy (V : vec) (d : nat -> nat) := det_policy d /\ veq N (Td d V) (T V).
(** The crate's greedy policy: the lowest maximising action (ties -> lowest index). *)
Definition greedy_lowest (V : vec) : nat -> nat := fun s => bargmax (A s) (Q V s).

Theorem greedy_lowest_is_greedy : forall V, greedy V (greedy_lowest V).
Proof.
  intros V. split.
  - intros s Hs. apply bargmax_spec.
  - intros s Hs. unfold Td, T, greedy_lowest. apply bargmax_spec.
Qed.

(** The one-step backup is monotone and shifts by [g c]. *)
Lemma Q_mono : forall U V s a, vle N U V -> (s <= N)%nat -> (a <= A s)%nat -> Q U s a <= Q V s a.
Proof.
  intros U V s a H Hs Ha. unfold Q. apply Rplus_le_compat_l, Rmult_le_compat_l; [lra|].
  apply bsum_le. intros s' Hs'. apply Rmult_le_compat_l; [apply P_nonneg; auto | apply H; auto].
Qed.

Lemma Q_shift : forall V c s a, (s <= N)%nat -> (a <= A s)%nat -> Q (cadd V c) s a = Q V s a + g * c.
Proof.
  intros V c s a Hs Ha. unfold Q, cadd.
  rewrite (bsum_ext N _ (fun s' => P s a s' * V s' + P s a s' * c)) by (intros; ring).
  rewrite bsum_plus, bsum_scal_r, P_row_sum by auto. ring.
Qed.

(** ** Item 2 (monotonicity) and item 3 (shift-equivariance) *)
Theorem T_monotone : monotone N T.
Proof. intros U V H s Hs. unfold T. apply bmax_mono. intros a Ha. apply Q_mono; auto. Qed.

Theorem T_shift : shift_equivariant N g T.
Proof.
  intros V c s Hs. unfold T, cadd at 1.
  rewrite (bmax_ext (A s) _ (fun a => Q V s a + g * c)) by (intros; apply Q_shift; auto).
  apply bmax_shift.
Qed.

Theorem Tpi_monotone : forall pi, policy pi -> monotone N (Tpi pi).
Proof.
  intros pi Hpi U V H s Hs. unfold Tpi. destruct (Hpi s Hs) as [Hp _].
  apply bsum_le. intros a Ha. apply Rmult_le_compat_l; [auto | apply Q_mono; auto].
Qed.

Theorem Tpi_shift : forall pi, policy pi -> shift_equivariant N g (Tpi pi).
Proof.
  intros pi Hpi V c s Hs. unfold Tpi. unfold cadd at 2. destruct (Hpi s Hs) as [_ H1].
  rewrite (bsum_ext (A s) _ (fun a => pi s a * Q V s a + pi s a * (g * c)))
    by (intros; rewrite Q_shift by auto; ring).
  rewrite bsum_plus, bsum_scal_r, H1. unfold cadd. ring.
Qed.

Theorem Td_monotone : forall d, det_policy d -> monotone N (Td d).
Proof. intros d Hd U V H s Hs. unfold Td. apply Q_mono; auto. Qed.

Theorem Td_shift : forall d, det_policy d -> shift_equivariant N g (Td d).
Proof. intros d Hd V c s Hs. unfold Td, cadd at 2. apply Q_shift; auto. Qed.

(** ** Item 1: T, T_pi and T_d are g-contractions in the sup norm *)
Theorem T_contraction : forall U V, norm N (vsub (T U) (T V)) <= g * norm N (vsub U V).
Proof. apply mono_shift_contraction; auto using T_monotone, T_shift. Qed.

Theorem Tpi_contraction : forall pi, policy pi ->
  forall U V, norm N (vsub (Tpi pi U) (Tpi pi V)) <= g * norm N (vsub U V).
Proof. intros pi Hpi. apply mono_shift_contraction; auto using Tpi_monotone, Tpi_shift. Qed.

Theorem Td_contraction : forall d, det_policy d ->
  forall U V, norm N (vsub (Td d U) (Td d V)) <= g * norm N (vsub U V).
Proof. intros d Hd. apply mono_shift_contraction; auto using Td_monotone, Td_shift. Qed.

(** Item 4 (tightness): for [U = V + c 1], [||T U - T V|| = g |c|]. *)
Theorem T_contraction_tight : forall V c, norm N (vsub (T (cadd V c)) (T V)) = g * Rabs c.
Proof.
  intros V c. unfold norm.
  rewrite (bmax_ext N _ (fun _ => g * Rabs c)).
  - apply bmax_const.
  - intros s Hs. unfold vsub. rewrite T_shift by auto. unfold cadd.
    replace (T V s + g * c - T V s) with (g * c) by ring.
    rewrite Rabs_mult, Rabs_right by lra. reflexivity.
Qed.

(** ** BC-a: fixed points V* of T and V^pi of T_pi exist and are unique *)
Theorem T_fixed_point_exists : exists Vstar, fixed_point N T Vstar.
Proof.
  destruct (fixed_point_exists N g g_range T T_contraction (fun _ => 0)) as [Vs [H _]].
  exists Vs; exact H.
Qed.

Theorem T_fixed_point_unique : forall U V, fixed_point N T U -> fixed_point N T V -> veq N U V.
Proof. exact (fixed_point_unique N g g_range T T_contraction). Qed.

(** Value iteration converges from any start: [||T^k V0 - V*|| <= g^k ||V0 - V*||]. *)
Theorem value_iteration_converges : forall Vstar, fixed_point N T Vstar -> forall V0 k,
  norm N (vsub (iter k T V0) Vstar) <= g ^ k * norm N (vsub V0 Vstar).
Proof. intros Vstar H V0 k. apply (a_priori_bound N g g_range T T_contraction Vstar H V0 k). Qed.

Theorem Tpi_fixed_point_exists : forall pi, policy pi -> exists Vpi, fixed_point N (Tpi pi) Vpi.
Proof.
  intros pi Hpi.
  destruct (fixed_point_exists N g g_range (Tpi pi) (Tpi_contraction pi Hpi) (fun _ => 0)) as [Vs [H _]].
  exists Vs; exact H.
Qed.

Theorem Tpi_fixed_point_unique : forall pi, policy pi ->
  forall U V, fixed_point N (Tpi pi) U -> fixed_point N (Tpi pi) V -> veq N U V.
Proof. intros pi Hpi. exact (fixed_point_unique N g g_range (Tpi pi) (Tpi_contraction pi Hpi)). Qed.

Theorem Td_fixed_point_exists : forall d, det_policy d -> exists Vd, fixed_point N (Td d) Vd.
Proof.
  intros d Hd.
  destruct (fixed_point_exists N g g_range (Td d) (Td_contraction d Hd) (fun _ => 0)) as [Vs [H _]].
  exists Vs; exact H.
Qed.

(** ** BC-c: U <= T U implies U <= V*; U >= T U implies U >= V* (same for T_pi, V^pi) *)
Theorem T_subsolution : forall Vstar, fixed_point N T Vstar -> forall U, vle N U (T U) -> vle N U Vstar.
Proof. intros. eapply subsolution_le_fixed_point; eauto using T_monotone, T_shift. Qed.

Theorem T_supersolution : forall Vstar, fixed_point N T Vstar -> forall U, vle N (T U) U -> vle N Vstar U.
Proof. intros. eapply supersolution_ge_fixed_point; eauto using T_monotone, T_shift. Qed.

(** ** BC-d: V^pi <= V* for every policy (deterministic or stochastic) *)
Lemma Tpi_le_T : forall pi, policy pi -> forall V, vle N (Tpi pi V) (T V).
Proof.
  intros pi Hpi V s Hs. destruct (Hpi s Hs) as [Hp H1]. unfold Tpi, T.
  apply convex_le_bmax; auto.
Qed.

Theorem Vpi_le_Vstar : forall pi Vpi Vstar, policy pi ->
  fixed_point N (Tpi pi) Vpi -> fixed_point N T Vstar -> vle N Vpi Vstar.
Proof.
  intros pi Vpi Vstar Hpi Hf Hs. apply (T_subsolution Vstar Hs).
  intros s Hsn. rewrite <- (Hf s Hsn) at 1. apply Tpi_le_T; auto.
Qed.

Theorem Vd_le_Vstar : forall d Vd Vstar, det_policy d ->
  fixed_point N (Td d) Vd -> fixed_point N T Vstar -> vle N Vd Vstar.
Proof.
  intros d Vd Vstar Hd Hf Hs. apply (T_subsolution Vstar Hs).
  intros s Hsn. rewrite <- (Hf s Hsn) at 1. unfold Td, T. apply bmax_ge; auto.
Qed.

(** ** The matrix form of T_pi: [T_pi V = r_pi + g P_pi V] with
    [r_pi(s) = sum_a pi(a|s) r(s,a)] and [P_pi(s,s') = sum_a pi(a|s) P(s'|s,a)] *)
Definition r_pi (pi : nat -> nat -> R) (s : nat) : R := bsum (A s) (fun a => pi s a * r s a).
Definition P_pi (pi : nat -> nat -> R) (s s' : nat) : R := bsum (A s) (fun a => pi s a * P s a s').

Theorem Tpi_matrix_form : forall pi V s,
  Tpi pi V s = r_pi pi s + g * bsum N (fun s' => P_pi pi s s' * V s').
Proof.
  intros pi V s. unfold Tpi, Q, r_pi, P_pi.
  assert (E : bsum N (fun s' => bsum (A s) (fun a => pi s a * P s a s') * V s')
            = bsum (A s) (fun a => pi s a * bsum N (fun s' => P s a s' * V s'))).
  { rewrite (bsum_ext N _ (fun s' => bsum (A s) (fun a => pi s a * P s a s' * V s')))
      by (intros; rewrite <- bsum_scal_r; reflexivity).
    rewrite bsum_swap. apply bsum_ext. intros a Ha. rewrite <- bsum_scal_l.
    apply bsum_ext. intros; ring. }
  rewrite E, <- bsum_scal_l, <- bsum_plus. apply bsum_ext. intros; ring.
Qed.

(** [P_pi] is a stochastic matrix. *)
Lemma P_pi_stochastic : forall pi, policy pi -> forall s, (s <= N)%nat ->
  (forall s', (s' <= N)%nat -> 0 <= P_pi pi s s') /\ bsum N (P_pi pi s) = 1.
Proof.
  intros pi Hpi s Hs. destruct (Hpi s Hs) as [Hp H1]. split.
  - intros s' Hs'. apply bsum_nonneg. intros a Ha. apply Rmult_le_pos; auto.
  - unfold P_pi. rewrite bsum_swap.
    rewrite (bsum_ext (A s) _ (fun a => pi s a * 1)).
    + rewrite bsum_scal_r, H1. ring.
    + intros a Ha. rewrite bsum_scal_l, P_row_sum; auto.
Qed.

End MDP.
