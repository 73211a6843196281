(** * PolicyIteration: monotone improvement, optimality at the stop and the g^k rate
    (proofs/policy_iteration.md items 1 and 3)

    Deterministic policies [d] with values [V^d] (fixed points of [T_d]). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section PI.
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
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.

(** Policy improvement (any improving switch, e.g. the crate's thresholded Howard step): if
    [T_d' V^d >= V^d] then [V^d' >= T_d' V^d >= V^d]. *)
Theorem policy_improvement : forall d d' Vd Vd', det_policy N A d' ->
  fixed_point N (Td d) Vd -> fixed_point N (Td d') Vd' -> vle N Vd (Td d' Vd) ->
  vle N (Td d' Vd) Vd' /\ vle N Vd Vd'.
Proof.
  intros d d' Vd Vd' Hd' HVd HVd' Himp.
  assert (Hm := Td_monotone N A P r g g_range P_nonneg d' Hd').
  assert (H1 : vle N (Td d' Vd) Vd').
  { apply (subsolution_le_fixed_point N g g_range (Td d') Hm (Td_shift N A P r g P_row_sum d' Hd') Vd' HVd').
    apply Hm. exact Himp. }
  split; [exact H1|]. intros s Hs. eapply Rle_trans; [apply Himp; auto | apply H1; auto].
Qed.

(** Howard's step: the greedy policy [d'] of [V^d] satisfies [V^d' >= T V^d >= V^d]. *)
Theorem howard_improvement : forall d d' Vd Vd', det_policy N A d ->
  fixed_point N (Td d) Vd -> greedy N A P r g Vd d' -> fixed_point N (Td d') Vd' ->
  vle N (T Vd) Vd' /\ vle N Vd (T Vd).
Proof.
  intros d d' Vd Vd' Hd HVd [Hd' Hg] HVd'.
  assert (HTV : vle N Vd (T Vd)).
  { intros s Hs. rewrite <- (HVd s Hs) at 1. unfold Bellman.Td, Bellman.T. apply bmax_ge; auto. }
  assert (Himp : vle N Vd (Td d' Vd)) by (intros s Hs; rewrite (Hg s Hs); auto).
  destruct (policy_improvement d d' Vd Vd' Hd' HVd HVd' Himp) as [H1 _].
  split; [| exact HTV]. intros s Hs. rewrite <- (Hg s Hs). apply H1; auto.
Qed.

(** At the stop (no positive advantage: [T V^d = V^d]) the policy is optimal: [V^d = V*]. *)
Theorem pi_stop_optimal : forall d Vd, fixed_point N (Td d) Vd -> veq N (T Vd) Vd -> veq N Vd Vstar.
Proof.
  intros d Vd HVd H. apply (T_fixed_point_unique N A P r g g_range P_nonneg P_row_sum); auto.
Qed.

(** Item 3: along Howard's iteration [d_(k+1)] greedy w.r.t. [V^(d_k)],
    [V^(d_k) >= T^k V^(d_0)] and [||V* - V^(d_k)|| <= g^k ||V* - V^(d_0)||]. *)
Theorem pi_rate : forall (d : nat -> nat -> nat) (W : nat -> vec),
  (forall k, det_policy N A (d k)) ->
  (forall k, fixed_point N (Td (d k)) (W k)) ->
  (forall k, greedy N A P r g (W k) (d (S k))) ->
  forall k, vle N (iter k T (W O)) (W k) /\ norm N (vsub Vstar (W k)) <= g ^ k * norm N (vsub Vstar (W O)).
Proof.
  intros d W Hd HW Hg.
  assert (Hle : forall k, vle N (iter k T (W O)) (W k)).
  { induction k; [intros s Hs; simpl; lra|].
    intros s Hs. simpl iter.
    destruct (howard_improvement (d k) (d (S k)) (W k) (W (S k)) (Hd k) (HW k) (Hg k) (HW (S k))) as [H1 _].
    eapply Rle_trans; [| apply H1; auto].
    apply (T_monotone N A P r g g_range P_nonneg); auto. }
  assert (Hstar_all : forall j, veq N (iter j T Vstar) Vstar).
  { induction j as [|j IH]; intros s Hs; simpl; auto.
    rewrite <- (Vstar_fixed s Hs).
    apply Rle_antisym; apply (T_monotone N A P r g g_range P_nonneg); auto;
      intros i Hi; rewrite IH by auto; lra. }
  intros k. split; [apply Hle|].
  assert (Hup : vle N (W k) Vstar) by (eapply (Vd_le_Vstar N A P r g); eauto).
  assert (Hstar : veq N (iter k T Vstar) Vstar) by apply Hstar_all.
  (* 0 <= V* - W_k <= T^k V* - T^k W_0 *)
  assert (Hc : forall j, norm N (vsub (iter j T Vstar) (iter j T (W O))) <= g ^ j * norm N (vsub Vstar (W O))).
  { induction j; simpl; [lra|].
    eapply Rle_trans; [apply (T_contraction N A P r g g_range P_nonneg P_row_sum)|].
    rewrite Rmult_assoc. apply Rmult_le_compat_l; [lra | exact IHj]. }
  eapply Rle_trans; [| apply (Hc k)].
  apply norm_le. intros s Hs. change (vsub Vstar (W k) s) with (Vstar s - W k s).
  pose proof (Hle k s Hs) as H1. pose proof (Hup s Hs) as H2. pose proof (Hstar s Hs) as H3.
  pose proof (norm_ge N (vsub (iter k T Vstar) (iter k T (W O))) s Hs) as H4.
  change (vsub (iter k T Vstar) (iter k T (W O)) s) with (iter k T Vstar s - iter k T (W O) s) in H4.
  pose proof (Rle_abs (iter k T Vstar s - iter k T (W O) s)) as H5.
  rewrite Rabs_right by lra. lra.
Qed.
End PI.
