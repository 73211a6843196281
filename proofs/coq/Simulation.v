(** * Simulation: the simulation lemma, discounted (proofs/simulation_lemma.md items 1 and 2)

    Two models (P, r) and (Ph, rh) on the same states and actions, one stochastic policy pi,
    V = V^pi of the first, Vh = V^pi of the second.  With eps_r >= |r - rh| and
    eps_P >= ||P(.|s,a) - Ph(.|s,a)||_1 at every pair:
      ||V - Vh|| <= (eps_r + g eps_P sp(V)/2) / (1 - g),
    and V - Vh is the value, in the second model, of the reward (r - rh) + g (P - Ph) V. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman SpanContraction.
Open Scope R_scope.

Section Sim.
Variable N : nat.
Variable A : nat -> nat.
Variables P Ph : nat -> nat -> nat -> R.
Variables r rh : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis Ph_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= Ph s a s'.
Hypothesis Ph_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (Ph s a) = 1.
Variable pi : nat -> nat -> R.
Hypothesis pi_pol : policy N A pi.
Variables V Vh : vec.
Hypothesis V_fixed : fixed_point N (Tpi N A P r g pi) V.
Hypothesis Vh_fixed : fixed_point N (Tpi N A Ph rh g pi) Vh.

(** Item 1 (identity, value form). *)
Definition sim_reward (s a : nat) : R := r s a - rh s a + g * bsum N (fun x => (P s a x - Ph s a x) * V x).

Theorem simulation_identity : fixed_point N (Tpi N A Ph sim_reward g pi) (vsub V Vh).
Proof.
  intros s Hs. unfold vsub at 2. rewrite <- (V_fixed s Hs), <- (Vh_fixed s Hs) at 1.
  unfold Tpi, Q, sim_reward, vsub. rewrite <- bsum_minus. apply bsum_ext. intros a Ha.
  rewrite (bsum_ext N (fun x => (P s a x - Ph s a x) * V x) (fun x => P s a x * V x - Ph s a x * V x)) by (intros; ring).
  rewrite (bsum_ext N (fun s' => Ph s a s' * (V s' - Vh s')) (fun x => Ph s a x * V x - Ph s a x * Vh x)) by (intros; ring).
  rewrite !bsum_minus. ring.
Qed.

(** Item 2 (bound). *)
Variables eps_r eps_P : R.
Hypothesis eps_r_bound : forall s a, (s <= N)%nat -> (a <= A s)%nat -> Rabs (r s a - rh s a) <= eps_r.
Hypothesis eps_P_bound : forall s a, (s <= N)%nat -> (a <= A s)%nat ->
  bsum N (fun x => Rabs (P s a x - Ph s a x)) <= eps_P.

Lemma dot_abs_le : forall s a, (s <= N)%nat -> (a <= A s)%nat ->
  Rabs (bsum N (fun x => (P s a x - Ph s a x) * V x)) <= eps_P * span N V / 2.
Proof.
  intros s a Hs Ha.
  assert (Hsp : 0 <= span N V) by (unfold span, vmax, vmin; pose proof (bmin_le_bmax N V); lra).
  pose proof (diff_dot_le N (P s a) (Ph s a) V (P_row_sum s a Hs Ha) (Ph_row_sum s a Hs Ha)) as H1.
  pose proof (diff_dot_le N (Ph s a) (P s a) V (Ph_row_sum s a Hs Ha) (P_row_sum s a Hs Ha)) as H2.
  rewrite (bsum_ext N (fun x => Rabs (Ph s a x - P s a x)) (fun x => Rabs (P s a x - Ph s a x)))
    in H2 by (intros; apply Rabs_minus_sym).
  rewrite (bsum_ext N (fun x => (Ph s a x - P s a x) * V x) (fun x => - ((P s a x - Ph s a x) * V x)))
    in H2 by (intros; ring).
  assert (E : bsum N (fun x => - ((P s a x - Ph s a x) * V x)) = - bsum N (fun x => (P s a x - Ph s a x) * V x)).
  { rewrite (bsum_ext N _ (fun x => -1 * ((P s a x - Ph s a x) * V x))) by (intros; ring).
    rewrite bsum_scal_l. ring. }
  rewrite E in H2.
  pose proof (eps_P_bound s a Hs Ha) as HeP.
  assert (bsum N (fun x => Rabs (P s a x - Ph s a x)) / 2 * span N V <= eps_P * span N V / 2).
  { replace (eps_P * span N V / 2) with (eps_P / 2 * span N V) by (unfold Rdiv; ring).
    apply Rmult_le_compat_r; [exact Hsp|]. unfold Rdiv. apply Rmult_le_compat_r; [lra | exact HeP]. }
  apply Rabs_le. split; lra.
Qed.

Lemma convex_abs_le : forall k (w f : nat -> R) b, (forall a, (a <= k)%nat -> 0 <= w a) -> bsum k w = 1 ->
  (forall a, (a <= k)%nat -> Rabs (f a) <= b) -> Rabs (bsum k (fun a => w a * f a)) <= b.
Proof.
  intros k w f b Hw H1 Hf. apply Rabs_le. split.
  - apply Rle_trans with (bsum k (fun a => w a * - b)).
    + rewrite bsum_scal_r, H1. lra.
    + apply bsum_le. intros a Ha. apply Rmult_le_compat_l; [auto|].
      pose proof (Hf a Ha). pose proof (Rle_abs (- f a)). rewrite Rabs_Ropp in H0. lra.
  - apply Rle_trans with (bsum k (fun a => w a * b)).
    + apply bsum_le. intros a Ha. apply Rmult_le_compat_l; [auto|].
      pose proof (Hf a Ha). pose proof (Rle_abs (f a)). lra.
    + rewrite bsum_scal_r, H1. lra.
Qed.

Theorem simulation_bound : norm N (vsub V Vh) <= (eps_r + g * eps_P * span N V / 2) / (1 - g).
Proof.
  eapply Rle_trans.
  { apply (residual_bound N g g_range (Tpi N A Ph rh g pi)
             (Tpi_contraction N A Ph rh g g_range Ph_nonneg Ph_row_sum pi pi_pol) Vh Vh_fixed V). }
  unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
  apply norm_le. intros s Hs. change (vsub (Tpi N A Ph rh g pi V) V s) with (Tpi N A Ph rh g pi V s - V s).
  rewrite <- (V_fixed s Hs). destruct (pi_pol s Hs) as [Hp H1].
  unfold Tpi. rewrite <- bsum_minus.
  rewrite (bsum_ext (A s) _ (fun a => pi s a * (Q N Ph rh g V s a - Q N P r g V s a))) by (intros; ring).
  apply convex_abs_le; auto.
  intros a Ha. unfold Q.
  replace (rh s a + g * bsum N (fun s' => Ph s a s' * V s') - (r s a + g * bsum N (fun s' => P s a s' * V s')))
    with (- ((r s a - rh s a) + g * bsum N (fun x => (P s a x - Ph s a x) * V x))).
  - rewrite Rabs_Ropp. eapply Rle_trans; [apply Rabs_triang|].
    rewrite Rabs_mult, (Rabs_right g) by lra.
    pose proof (eps_r_bound s a Hs Ha). pose proof (dot_abs_le s a Hs Ha).
    assert (g * Rabs (bsum N (fun x => (P s a x - Ph s a x) * V x)) <= g * (eps_P * span N V / 2))
      by (apply Rmult_le_compat_l; lra).
    replace (g * eps_P * span N V / 2) with (g * (eps_P * span N V / 2)) by (unfold Rdiv; ring). lra.
  - rewrite (bsum_ext N (fun x => (P s a x - Ph s a x) * V x) (fun x => P s a x * V x - Ph s a x * V x)) by (intros; ring).
    rewrite bsum_minus. ring.
Qed.
End Sim.
