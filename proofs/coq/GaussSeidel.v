(** * GaussSeidel: the Gauss–Seidel operator and the bounds of the Gauss–Seidel loop
    (proofs/value_iteration_error.md, "Gauss–Seidel lemma"; src/plan/value_iteration.rs,
    [gauss_seidel_run])

    States are updated in place in the order 0, 1, ..., N; state [m] is updated with the
    Bellman backup of the current vector, whose entries below [m] are already updated:
      (G V)(s) = max_a [ r(s,a) + g sum_(s'<s) P(s'|s,a) (G V)(s') + g sum_(s'>=s) P(s'|s,a) V(s') ]. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman MacQueen.
Open Scope R_scope.

Section GS.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation T := (T N A P r g).

(** [gs_upto V m]: the vector after the in-place updates of states 0..m-1. *)
Fixpoint gs_upto (V : vec) (m : nat) : vec :=
  match m with
  | O => V
  | S m' => fun s => if Nat.eqb s m' then T (gs_upto V m') m' else gs_upto V m' s
  end.
(** One Gauss–Seidel sweep. *)
Definition G (V : vec) : vec := gs_upto V (S N).

Lemma T_veq : forall X Y, veq N X Y -> forall s, (s <= N)%nat -> T X s = T Y s.
Proof.
  intros X Y H s Hs. apply Rle_antisym; apply (T_monotone N A P r g g_range P_nonneg); auto;
  intros i Hi; rewrite H by auto; lra.
Qed.

(** Entries not yet reached are unchanged. *)
Lemma gs_upto_above : forall V m s, (m <= s)%nat -> gs_upto V m s = V s.
Proof.
  intros V m. induction m; intros s Hs; simpl; auto.
  destruct (Nat.eqb_spec s m); [lia | apply IHm; lia].
Qed.

(** An updated entry keeps the value of its update: [(G V)(s) = (T W_s)(s)] with
    [W_s = gs_upto V s] = ((G V)(0..s-1), V(s..N)), the form of the prose proof. *)
Lemma gs_upto_below : forall V m s, (s < m)%nat -> gs_upto V m s = T (gs_upto V s) s.
Proof.
  intros V m. induction m; intros s Hs; [lia|]. simpl.
  destruct (Nat.eqb_spec s m) as [->|Hne]; [reflexivity | apply IHm; lia].
Qed.

Theorem G_formula : forall V s, (s <= N)%nat -> G V s = T (gs_upto V s) s.
Proof. intros. unfold G. apply gs_upto_below. lia. Qed.

(** ** G is monotone *)
Lemma gs_upto_mono : forall U V m, vle N U V -> vle N (gs_upto U m) (gs_upto V m).
Proof.
  intros U V m H. induction m; simpl; auto.
  intros s Hs. destruct (Nat.eqb_spec s m) as [->|Hne].
  - apply (T_monotone N A P r g g_range P_nonneg); auto.
  - apply IHm; auto.
Qed.

Theorem G_monotone : monotone N G.
Proof. intros U V H. apply gs_upto_mono; auto. Qed.

(** ** G is a g-contraction in the sup norm *)
Lemma gs_upto_contr : forall U V m s, (s <= N)%nat -> (s < m)%nat ->
  Rabs (gs_upto U m s - gs_upto V m s) <= g * norm N (vsub U V).
Proof.
  intros U V m. induction m; intros s Hs Hsm; [lia|].
  set (delta := norm N (vsub U V)).
  assert (Hd : 0 <= delta) by apply norm_nonneg.
  assert (Hgd : g * delta <= delta) by (rewrite <- (Rmult_1_l delta) at 2; apply Rmult_le_compat_r; lra).
  (* before step m, every entry differs by at most delta *)
  assert (Hprev : norm N (vsub (gs_upto U m) (gs_upto V m)) <= delta).
  { apply norm_le. intros i Hi. unfold vsub. destruct (Nat.lt_ge_cases i m).
    - eapply Rle_trans; [apply IHm; auto|]. exact Hgd.
    - rewrite !gs_upto_above by auto. apply (norm_ge N (vsub U V) i Hi). }
  simpl. destruct (Nat.eqb_spec s m) as [->|Hne].
  - eapply Rle_trans; [apply (norm_ge N (vsub (T (gs_upto U m)) (T (gs_upto V m))) m Hs)|].
    eapply Rle_trans; [apply (T_contraction N A P r g g_range P_nonneg P_row_sum)|].
    apply Rmult_le_compat_l; lra.
  - apply IHm; auto. lia.
Qed.

Theorem G_contraction : contraction N g G.
Proof.
  intros U V. apply norm_le. intros s Hs. unfold vsub at 1. apply gs_upto_contr; auto. lia.
Qed.

(** ** V* is the fixed point of G (and the only one) *)
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.

Lemma gs_upto_fixed : forall m, veq N (gs_upto Vstar m) Vstar.
Proof.
  induction m; intros s Hs; simpl; auto.
  destruct (Nat.eqb_spec s m) as [->|Hne]; auto.
  rewrite (T_veq _ _ IHm m Hs). apply Vstar_fixed; auto.
Qed.

Theorem G_fixed_point : fixed_point N G Vstar.
Proof. intros s Hs. apply gs_upto_fixed; auto. Qed.

Theorem G_fixed_point_unique : forall V, fixed_point N G V -> veq N V Vstar.
Proof. intros V H. apply (fixed_point_unique N g g_range G G_contraction); auto. apply G_fixed_point. Qed.

(** ** The Gauss–Seidel a posteriori bound and the loop's certificate:
    [||G w - V*|| <= g/(1-g) ||G w - w||], so with [change = ||G w - w||] and any slack >= 0,
    [G w - (c change + slack) <= V* <= G w + (c change + slack)]: the loop's in-loop [bound]
    and the prior bounds [lower]/[upper] it hands to [certify_with_prior]. *)
Theorem gs_a_posteriori : forall w, norm N (vsub (G w) Vstar) <= g / (1 - g) * norm N (vsub (G w) w).
Proof. intros w. apply (a_posteriori_bound N g g_range G G_contraction Vstar G_fixed_point). Qed.

Theorem gs_prior_sound : forall w slack, 0 <= slack -> forall s, (s <= N)%nat ->
  G w s - (g / (1 - g) * norm N (vsub (G w) w) + slack) <= Vstar s <=
  G w s + (g / (1 - g) * norm N (vsub (G w) w) + slack).
Proof.
  intros w slack Hsl s Hs. pose proof (gs_a_posteriori w).
  pose proof (norm_ge N (vsub (G w) Vstar) s Hs). change (vsub (G w) Vstar s) with (G w s - Vstar s) in H0.
  pose proof (Rle_abs (G w s - Vstar s)). pose proof (Rle_abs (- (G w s - Vstar s))).
  rewrite Rabs_Ropp in H2. split; lra.
Qed.

(** The returned bound of the Gauss–Seidel loop when it stops on its own bound: the values
    [v = G w] certified with [certify_with_prior] and the prior of [gs_prior_sound]. *)
Theorem gs_returned_bound_sound : forall w s1 s2 d Vd, 0 <= s1 -> 0 <= s2 ->
  greedy N A P r g (G w) d -> fixed_point N (Td N P r g d) Vd ->
  norm N (vsub (G w) Vstar) <=
    cert_bound N (G w)
      (meet_lower (cert_lower N A P r g (G w) s2) (fun s => G w s - (g / (1 - g) * norm N (vsub (G w) w) + s1)))
      (meet_upper (cert_upper N A P r g (G w) s2) (fun s => G w s + (g / (1 - g) * norm N (vsub (G w) w) + s1))) /\
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower N A P r g (G w) s2) (cert_upper N A P r g (G w) s2).
Proof.
  intros w s1 s2 d Vd H1 H2 Hg HVd.
  destruct (certify_with_prior_sound N A P r g g_range P_nonneg P_row_sum Vstar Vstar_fixed (G w) s2 d Vd
              (fun s => G w s - (g / (1 - g) * norm N (vsub (G w) w) + s1))
              (fun s => G w s + (g / (1 - g) * norm N (vsub (G w) w) + s1)) H2 Hg HVd) as [_ [Hb Hl]].
  - intros s Hs. apply gs_prior_sound; auto.
  - split; auto.
Qed.

(** G is not shift-equivariant in general (so MacQueen's bounds do not apply to [G V - V]);
    what holds is [G(V + c 1) = G V + g c 1] at state 0 only, which we record. *)
Theorem G_shift_first_state : forall V c, G (cadd V c) 0%nat = G V 0%nat + g * c.
Proof.
  intros V c. rewrite !G_formula by lia. simpl gs_upto. apply (T_shift N A P r g P_row_sum). lia.
Qed.
End GS.
