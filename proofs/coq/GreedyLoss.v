(** * GreedyLoss: the loss of a greedy policy and Puterman's stopping rule
    (proofs/greedy_policy_loss.md)

    [d] greedy w.r.t. [V] means [T_d V = T V]; [V^d] is the fixed point of [T_d]. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section Greedy.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation T := (T N A P r g).
Local Notation Td := (Td N P r g).
Local Notation greedy := (greedy N A P r g).
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.

Let Tc := T_contraction N A P r g g_range P_nonneg P_row_sum.

Lemma norm_sub_veq_l : forall X X' Y, veq N X X' -> norm N (vsub X Y) = norm N (vsub X' Y).
Proof. intros X X' Y H. unfold norm, vsub. apply bmax_ext. intros s Hs. rewrite H; auto. Qed.

(** (a) Singh & Yee: [||V - V*|| <= eps] implies [0 <= V* - V^d <= 2 g eps/(1-g)]. *)
Theorem greedy_loss_from_error : forall V d Vd eps, greedy V d -> fixed_point N (Td d) Vd ->
  norm N (vsub V Vstar) <= eps ->
  forall s, (s <= N)%nat -> 0 <= Vstar s - Vd s <= 2 * g * eps / (1 - g).
Proof.
  intros V d Vd eps [Hd Hg] HVd He.
  set (x := norm N (vsub Vstar Vd)).
  assert (H1 : norm N (vsub (T V) Vstar) <= g * eps).
  { eapply Rle_trans; [apply (norm_F_fixed N g T Tc Vstar Vstar_fixed)|].
    apply Rmult_le_compat_l; lra. }
  assert (H2 : norm N (vsub (T V) Vd) <= g * (eps + x)).
  { rewrite <- (norm_sub_veq_l (Td d V) (T V) Vd Hg).
    eapply Rle_trans; [apply (norm_F_fixed N g (Td d) (Td_contraction N A P r g g_range P_nonneg P_row_sum d Hd) Vd HVd)|].
    apply Rmult_le_compat_l; [lra|].
    eapply Rle_trans; [apply (norm_triangle N V Vstar Vd)|]. unfold x. lra. }
  assert (Hx : x <= 2 * g * eps / (1 - g)).
  { assert (x <= 2 * g * eps + g * x).
    { unfold x. eapply Rle_trans; [apply (norm_triangle N Vstar (T V) Vd)|].
      rewrite norm_sub_sym. fold x. lra. }
    apply Rmult_le_reg_r with (1 - g); [lra|]. unfold Rdiv.
    rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. lra. }
  intros s Hs. split.
  - pose proof (Vd_le_Vstar N A P r g g_range P_nonneg P_row_sum d Vd Vstar Hd HVd Vstar_fixed s Hs). lra.
  - pose proof (norm_ge N (vsub Vstar Vd) s Hs). change (vsub Vstar Vd s) with (Vstar s - Vd s) in H. fold x in H.
    pose proof (Rle_abs (Vstar s - Vd s)). lra.
Qed.

(** (b) Williams & Baird, Bellman-residual form:
    [||V* - V^d|| <= 2 g ||T V - V|| / (1-g)]. *)
Theorem greedy_loss_from_residual : forall V d Vd, greedy V d -> fixed_point N (Td d) Vd ->
  norm N (vsub Vstar Vd) <= 2 * g * norm N (vsub (T V) V) / (1 - g).
Proof.
  intros V d Vd [Hd Hg] HVd.
  set (delta := norm N (vsub (T V) V)).
  assert (Tdc := Td_contraction N A P r g g_range P_nonneg P_row_sum d Hd).
  assert (H1 : norm N (vsub V Vstar) <= delta / (1 - g))
    by apply (residual_bound N g g_range T Tc Vstar Vstar_fixed).
  assert (H2 : norm N (vsub V Vd) <= delta / (1 - g)).
  { unfold delta. rewrite <- (norm_sub_veq_l (Td d V) (T V) V Hg).
    apply (residual_bound N g g_range (Td d) Tdc Vd HVd). }
  assert (H3 : norm N (vsub (T V) Vstar) <= g * (delta / (1 - g))).
  { eapply Rle_trans; [apply (norm_F_fixed N g T Tc Vstar Vstar_fixed)|]. apply Rmult_le_compat_l; lra. }
  assert (H4 : norm N (vsub (T V) Vd) <= g * (delta / (1 - g))).
  { rewrite <- (norm_sub_veq_l (Td d V) (T V) Vd Hg).
    eapply Rle_trans; [apply (norm_F_fixed N g (Td d) Tdc Vd HVd)|]. apply Rmult_le_compat_l; lra. }
  eapply Rle_trans; [apply (norm_triangle N Vstar (T V) Vd)|].
  rewrite norm_sub_sym. replace (2 * g * delta / (1 - g)) with (g * (delta / (1 - g)) + g * (delta / (1 - g)))
    by (field; lra). lra.
Qed.

(** (c) Puterman's stopping rule: [V1 = T V0], [delta = ||V1 - V0|| <= eps (1-g)/(2g)] (g > 0),
    [d] greedy w.r.t. [V1].  Then [||V1 - V*|| <= eps/2], [||V^d - V1|| <= eps/2],
    [||V^d - V*|| <= eps], and the sharper [||V* - V^d|| <= 2 g^2 delta/(1-g)]. *)
Theorem puterman_stopping_rule : forall V0 d Vd eps, 0 < g ->
  greedy (T V0) d -> fixed_point N (Td d) Vd ->
  norm N (vsub (T V0) V0) <= eps * (1 - g) / (2 * g) ->
  norm N (vsub (T V0) Vstar) <= eps / 2 /\
  norm N (vsub Vd (T V0)) <= eps / 2 /\
  norm N (vsub Vd Vstar) <= eps /\
  norm N (vsub Vstar Vd) <= 2 * g ^ 2 * norm N (vsub (T V0) V0) / (1 - g).
Proof.
  intros V0 d Vd eps Hg0 [Hd Hg] HVd Hdel.
  set (V1 := T V0). set (delta := norm N (vsub V1 V0)).
  assert (Tdc := Td_contraction N A P r g g_range P_nonneg P_row_sum d Hd).
  assert (Hc : 0 <= g / (1 - g)) by (apply c_nonneg; lra).
  assert (Hgd : g / (1 - g) * delta <= eps / 2).
  { eapply Rle_trans; [apply Rmult_le_compat_l; [exact Hc | exact Hdel]|]. right. field. lra. }
  (* residual of V1 is at most g delta *)
  assert (Hres : norm N (vsub (T V1) V1) <= g * delta) by (unfold V1, delta; apply Tc).
  assert (HA : norm N (vsub V1 Vstar) <= g / (1 - g) * delta)
    by (unfold V1, delta; apply (a_posteriori_bound N g g_range T Tc Vstar Vstar_fixed)).
  assert (HB : norm N (vsub Vd V1) <= g / (1 - g) * delta).
  { rewrite norm_sub_sym.
    eapply Rle_trans; [apply (residual_bound N g g_range (Td d) Tdc Vd HVd)|].
    rewrite <- (norm_sub_veq_l (T V1)) by (intros s Hs; symmetry; apply Hg; auto).
    replace (g / (1 - g) * delta) with (g * delta / (1 - g)) by (field; lra).
    unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra | exact Hres]. }
  split; [lra | split; [lra | split]].
  - eapply Rle_trans; [apply (norm_triangle N Vd V1 Vstar)|]. lra.
  - eapply Rle_trans; [apply (greedy_loss_from_residual V1 d Vd (conj Hd Hg) HVd)|].
    replace (2 * g ^ 2 * delta / (1 - g)) with (2 * g * (g * delta) / (1 - g)) by (field; lra).
    unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
    apply Rmult_le_compat_l; [lra | exact Hres].
Qed.
End Greedy.
