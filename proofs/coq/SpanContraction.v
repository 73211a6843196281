(** * SpanContraction: the span contraction with the Dobrushin coefficient kappa
    (proofs/macqueen_bounds.md item 2)

    [sp(T V - T U) <= g kappa sp(V - U)] for any [kappa] with
    [1/2 sum_x |P(x|s,a) - P(x|s',a')| <= kappa] for all state-action pairs; hence for value
    iteration [sp(D_k) <= (g kappa)^k sp(D_0)], [D_k = V_(k+1) - V_k]. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section Span.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Variable kappa : R.
Hypothesis kappa_bound : forall s a s' a', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> (a' <= A s')%nat ->
  bsum N (fun x => Rabs (P s a x - P s' a' x)) / 2 <= kappa.

Local Notation T := (T N A P r g).
Local Notation Q := (Q N P r g).

(** For probability vectors p, q: [(p - q).w <= 1/2 ||p - q||_1 sp(w)]. *)
Lemma diff_dot_le : forall (p q w : vec), bsum N p = 1 -> bsum N q = 1 ->
  bsum N (fun x => (p x - q x) * w x) <= bsum N (fun x => Rabs (p x - q x)) / 2 * span N w.
Proof.
  intros p q w Hp Hq.
  set (m := (vmax N w + vmin N w) / 2).
  assert (E : bsum N (fun x => (p x - q x) * w x) = bsum N (fun x => (p x - q x) * (w x - m))).
  { rewrite (bsum_ext N (fun x => (p x - q x) * (w x - m)) (fun x => (p x - q x) * w x - (p x - q x) * m))
      by (intros; ring).
    rewrite bsum_minus, bsum_scal_r, bsum_minus, Hp, Hq. ring. }
  rewrite E.
  replace (bsum N (fun x => Rabs (p x - q x)) / 2 * span N w)
    with (bsum N (fun x => Rabs (p x - q x) * (span N w / 2))) by (rewrite bsum_scal_r; field).
  apply bsum_le. intros x Hx.
  assert (Hw : Rabs (w x - m) <= span N w / 2).
  { pose proof (vmax_ge N w x Hx). pose proof (vmin_le N w x Hx). unfold span, m.
    apply Rabs_le. split; lra. }
  eapply Rle_trans; [apply Rle_abs|]. rewrite Rabs_mult.
  apply Rmult_le_compat_l; [apply Rabs_pos | exact Hw].
Qed.

Lemma Q_diff : forall V U s a, Q V s a - Q U s a = g * bsum N (fun x => P s a x * V x - P s a x * U x).
Proof. intros. unfold Bellman.Q. rewrite bsum_minus. ring. Qed.

Theorem span_contraction_kappa : forall V U,
  span N (vsub (T V) (T U)) <= g * kappa * span N (vsub V U).
Proof.
  intros V U.
  set (w := vsub V U).
  destruct (bmax_attained N (vsub (T V) (T U))) as [s [Hs Es]].
  destruct (bmin_attained N (vsub (T V) (T U))) as [s' [Hs' Es']].
  unfold span, vmax, vmin. rewrite Es, Es'. unfold vsub at 1 2.
  destruct (bargmax_spec (A s) (Q V s)) as [Ha Ea]. set (a := bargmax (A s) (Q V s)) in *.
  destruct (bargmax_spec (A s') (Q U s')) as [Ha' Ea']. set (a' := bargmax (A s') (Q U s')) in *.
  (* (TV - TU)(s) <= Q_V(s,a) - Q_U(s,a), (TV - TU)(s') >= Q_V(s',a') - Q_U(s',a') *)
  assert (H1 : T V s - T U s <= Q V s a - Q U s a).
  { unfold Bellman.T at 1. rewrite <- Ea. pose proof (bmax_ge (A s) (Q U s) a Ha). unfold Bellman.T. lra. }
  assert (H2 : Q V s' a' - Q U s' a' <= T V s' - T U s').
  { unfold Bellman.T at 2. rewrite <- Ea'. pose proof (bmax_ge (A s') (Q V s') a' Ha'). unfold Bellman.T. lra. }
  rewrite Q_diff in H1, H2.
  assert (H3 : bsum N (fun x => P s a x * V x - P s a x * U x) - bsum N (fun x => P s' a' x * V x - P s' a' x * U x)
               = bsum N (fun x => (P s a x - P s' a' x) * w x)).
  { rewrite <- bsum_minus. apply bsum_ext. intros. unfold w, vsub. ring. }
  pose proof (diff_dot_le (P s a) (P s' a') w (P_row_sum s a Hs Ha) (P_row_sum s' a' Hs' Ha')) as H4.
  pose proof (kappa_bound s a s' a' Hs Ha Hs' Ha') as H5.
  assert (Hsp : 0 <= span N w) by (unfold span, vmax, vmin; pose proof (bmin_le_bmax N w); lra).
  assert (H6 : bsum N (fun x => Rabs (P s a x - P s' a' x)) / 2 * span N w <= kappa * span N w)
    by (apply Rmult_le_compat_r; auto).
  unfold span, vmax, vmin in H4, H6 |- *. fold w.
  assert (H7 : g * (bsum N (fun x => P s a x * V x - P s a x * U x) - bsum N (fun x => P s' a' x * V x - P s' a' x * U x))
               <= g * (kappa * (bmax N w - bmin N w))).
  { apply Rmult_le_compat_l; [lra|]. rewrite H3. lra. }
  lra.
Qed.

(** For value iteration, [sp(V_(k+1) - V_k) <= (g kappa)^k sp(V_1 - V_0)]. *)
Theorem vi_span_decay : forall V0 k,
  span N (vsub (iter (S k) T V0) (iter k T V0)) <= (g * kappa) ^ k * span N (vsub (T V0) V0).
Proof.
  intros V0 k. induction k; simpl; [lra|].
  eapply Rle_trans; [apply span_contraction_kappa|].
  assert (Hk : 0 <= kappa).
  { pose proof (kappa_bound 0 0 0 0 ltac:(lia) ltac:(lia) ltac:(lia) ltac:(lia)).
    assert (0 <= bsum N (fun x => Rabs (P 0 0 x - P 0 0 x)) / 2).
    { unfold Rdiv. apply Rmult_le_pos; [apply bsum_nonneg; intros; apply Rabs_pos | lra]. }
    lra. }
  simpl in IHk. simpl pow. rewrite (Rmult_assoc (g * kappa)).
  apply Rmult_le_compat_l; [apply Rmult_le_pos; lra | exact IHk].
Qed.
End Span.
