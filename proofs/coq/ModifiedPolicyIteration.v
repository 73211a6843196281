(** * ModifiedPolicyIteration: the monotone sandwich (proofs/modified_policy_iteration.md)

    [d_(k+1)] greedy w.r.t. [u_k], [u_(k+1) = (T_(d_(k+1)))^(m_k) u_k] with [m_k >= 1].
    Under [T u_0 >= u_0]: [T^k u_0 <= u_k <= V^(d_k) <= V*], [T u_k >= u_k], [u_k >= u_(k-1)],
    and [||V* - u_k|| <= g^k ||V* - u_0||]. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section MPI.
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

Lemma vle_trans : forall X Y Z, vle N X Y -> vle N Y Z -> vle N X Z.
Proof. intros X Y Z H1 H2 s Hs. eapply Rle_trans; [apply H1 | apply H2]; auto. Qed.

Lemma Td_le_T : forall d V, det_policy N A d -> vle N (Td d V) (T V).
Proof. intros d V Hd s Hs. unfold Bellman.Td, Bellman.T. apply bmax_ge; auto. Qed.

(** The lemma: if [T u >= u] and [d] is greedy w.r.t. [u], then for [j >= 1],
    [w_j = T_d^j u] satisfies [T u <= w_j <= V^d], [w_j <= T_d w_j] and [T w_j >= w_j]. *)
Lemma mpi_lemma : forall u d Vd, vle N u (T u) -> greedy N A P r g u d -> fixed_point N (Td d) Vd ->
  forall j, (1 <= j)%nat ->
    vle N (T u) (iter j (Td d) u) /\ vle N (iter j (Td d) u) Vd /\
    vle N (iter j (Td d) u) (Td d (iter j (Td d) u)) /\ vle N (iter j (Td d) u) (T (iter j (Td d) u)).
Proof.
  intros u d Vd Hu [Hd Hg] HVd.
  assert (Hm := Td_monotone N A P r g g_range P_nonneg d Hd).
  assert (Hsh := Td_shift N A P r g P_row_sum d Hd).
  (* the iterates increase from j = 0 *)
  assert (Hinc : forall j, vle N (iter j (Td d) u) (iter (S j) (Td d) u)).
  { induction j.
    - intros s Hs. simpl. rewrite (Hg s Hs). apply Hu; auto.
    - simpl. apply Hm. exact IHj. }
  assert (Hge : forall j, vle N (T u) (iter (S j) (Td d) u)).
  { induction j.
    - intros s Hs. simpl. rewrite (Hg s Hs). lra.
    - eapply vle_trans; [exact IHj | apply Hinc]. }
  intros j Hj. destruct j as [|j]; [lia|].
  split; [apply Hge | split; [| split]].
  - apply (subsolution_le_fixed_point N g g_range (Td d) Hm Hsh Vd HVd). apply (Hinc (S j)).
  - apply (Hinc (S j)).
  - eapply vle_trans; [apply (Hinc (S j)) | apply Td_le_T; auto].
Qed.

Variable u : nat -> vec.
Variable d : nat -> nat -> nat.
Variable m : nat -> nat.
Variable W : nat -> vec.                (** W k = V^(d k) *)
Hypothesis m_pos : forall k, (1 <= m k)%nat.
Hypothesis d_greedy : forall k, greedy N A P r g (u k) (d (S k)).
Hypothesis u_step : forall k, u (S k) = iter (m k) (Td (d (S k))) (u k).
Hypothesis W_fixed : forall k, fixed_point N (Td (d k)) (W k).
Hypothesis u0_cond : vle N (u O) (T (u O)).

Theorem mpi_sandwich : forall k,
  vle N (u k) (T (u k)) /\ vle N (iter k T (u O)) (u k) /\
  (1 <= k -> vle N (u k) (W k) /\ vle N (W k) Vstar /\ vle N (u (pred k)) (u k))%nat.
Proof.
  induction k as [|k IH].
  - split; [exact u0_cond | split; [intros s Hs; simpl; lra | intros H; lia]].
  - destruct IH as [H1 [H2 _]].
    destruct (mpi_lemma (u k) (d (S k)) (W (S k)) H1 (d_greedy k) (W_fixed (S k)) (m k) (m_pos k))
      as [L1 [L2 [_ L4]]].
    rewrite <- u_step in L1, L2, L4.
    split; [exact L4 | split; [| intros _; split; [exact L2 | split]]].
    + eapply vle_trans; [| exact L1]. simpl iter.
      apply (T_monotone N A P r g g_range P_nonneg). exact H2.
    + eapply (Vd_le_Vstar N A P r g); eauto. apply (proj1 (d_greedy k)).
    + simpl pred. eapply vle_trans; [exact H1 | exact L1].
Qed.

(** The rate: [||V* - u_k|| <= g^k ||V* - u_0||], and [0 <= V* - V^(d_k) <= V* - u_k]. *)
Theorem mpi_rate : forall k, norm N (vsub Vstar (u k)) <= g ^ k * norm N (vsub Vstar (u O)).
Proof.
  intros k.
  assert (Hup : vle N (u k) Vstar).
  { destruct k as [|k].
    - apply (T_subsolution N A P r g g_range P_nonneg P_row_sum Vstar Vstar_fixed). exact u0_cond.
    - destruct (mpi_sandwich (S k)) as [_ [_ H]]. destruct (H ltac:(lia)) as [Ha [Hb _]].
      eapply vle_trans; eauto. }
  destruct (mpi_sandwich k) as [_ [Hlow _]].
  assert (Hstar : forall j, veq N (iter j T Vstar) Vstar).
  { induction j as [|j IHj]; intros s Hs; simpl; auto.
    rewrite <- (Vstar_fixed s Hs).
    apply Rle_antisym; apply (T_monotone N A P r g g_range P_nonneg); auto;
      intros i Hi; rewrite IHj by auto; lra. }
  assert (Hc : forall j, norm N (vsub (iter j T Vstar) (iter j T (u O))) <= g ^ j * norm N (vsub Vstar (u O))).
  { induction j; simpl; [lra|].
    eapply Rle_trans; [apply (T_contraction N A P r g g_range P_nonneg P_row_sum)|].
    rewrite Rmult_assoc. apply Rmult_le_compat_l; [lra | exact IHj]. }
  eapply Rle_trans; [| apply (Hc k)].
  apply norm_le. intros s Hs. change (vsub Vstar (u k) s) with (Vstar s - u k s).
  pose proof (Hlow s Hs). pose proof (Hup s Hs). pose proof (Hstar k s Hs).
  pose proof (norm_ge N (vsub (iter k T Vstar) (iter k T (u O))) s Hs) as H4.
  change (vsub (iter k T Vstar) (iter k T (u O)) s) with (iter k T Vstar s - iter k T (u O) s) in H4.
  pose proof (Rle_abs (iter k T Vstar s - iter k T (u O) s)).
  rewrite Rabs_right by lra. lra.
Qed.

(** The library's default start [u_0 = (min r/(1-g)) 1] satisfies the condition [T u_0 >= u_0]:
    for any [c <= r(s,a)] for all (s,a), [u_0 = c/(1-g)] does. *)
Theorem mpi_default_start : forall c, (forall s a, (s <= N)%nat -> (a <= A s)%nat -> c <= r s a) ->
  vle N (fun _ => c / (1 - g)) (T (fun _ => c / (1 - g))).
Proof.
  intros c Hc s Hs. unfold Bellman.T.
  eapply Rle_trans; [| apply (bmax_ge (A s) _ 0); lia].
  unfold Bellman.Q. rewrite bsum_scal_r, P_row_sum by (auto; lia).
  specialize (Hc s 0%nat Hs ltac:(lia)).
  replace (c / (1 - g)) with (c + g * (c / (1 - g) * 1)) at 1 by (field; lra). lra.
Qed.
End MPI.
