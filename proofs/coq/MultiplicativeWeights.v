(** * MultiplicativeWeights: the multiplicative-weights (Hedge(beta)) bound M1
    (proofs/multiplicative_weights.md, M1; Freund & Schapire 1999; used by MWAL)

    Actions [0..K'] (K = K'+1 >= 1), losses [l t i] in [0,1] for rounds [t < T] (any sequence,
    so adaptive adversaries are included), [beta] in (0,1), [eta = ln(1/beta)].  Weights
    [W_t(i) = beta^(L_t(i)) = exp(-eta L_t(i))] with [L_t(i) = sum_(s<t) l_s(i)],
    [p_t = W_t / sum_i W_t(i)].  Then for every [i]:
      sum_(t<T) p_t . l_t <= (ln(1/beta) L_T(i) + ln K) / (1 - beta). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim FiniteHorizon.
Open Scope R_scope.

(** [1 + y <= exp y] for every real [y]. *)
Lemma exp_ge_1_plus : forall y, 1 + y <= exp y.
Proof.
  intros y. destruct (Req_dec y 0) as [->|H].
  - rewrite exp_0. lra.
  - left. apply exp_ineq1. exact H.
Qed.

(** The chord of the convex [x |-> exp(-eta x)] on [0,1]:
    [exp(-eta x) <= 1 - (1 - exp(-eta)) x]. *)
Lemma exp_chord : forall eta x, 0 <= x <= 1 -> exp (- eta * x) <= 1 - (1 - exp (- eta)) * x.
Proof.
  intros eta x Hx. set (z := - eta * x).
  (* e^a >= e^z (1 + a - z) at a = 0 and a = -eta *)
  assert (H0 : exp z * (1 + (0 - z)) <= exp 0).
  { replace (exp 0) with (exp z * exp (0 - z)) by (rewrite <- exp_plus; f_equal; ring).
    apply Rmult_le_compat_l; [apply Rlt_le, exp_pos | apply exp_ge_1_plus]. }
  assert (H1 : exp z * (1 + (- eta - z)) <= exp (- eta)).
  { replace (exp (- eta)) with (exp z * exp (- eta - z)) by (rewrite <- exp_plus; f_equal; ring).
    apply Rmult_le_compat_l; [apply Rlt_le, exp_pos | apply exp_ge_1_plus]. }
  rewrite exp_0 in H0.
  assert (E : (1 - x) * (exp z * (1 + (0 - z))) + x * (exp z * (1 + (- eta - z))) = exp z)
    by (unfold z; ring).
  assert ((1 - x) * (exp z * (1 + (0 - z))) <= (1 - x) * 1) by (apply Rmult_le_compat_l; lra).
  assert (x * (exp z * (1 + (- eta - z))) <= x * exp (- eta)) by (apply Rmult_le_compat_l; lra).
  lra.
Qed.

Lemma bsum_one : forall k, bsum k (fun _ => 1) = INR (S k).
Proof.
  induction k; [simpl; reflexivity|].
  change (bsum (S k) (fun _ => 1)) with (bsum k (fun _ => 1) + 1). rewrite IHk.
  rewrite (S_INR (S k)). reflexivity.
Qed.

Lemma ln_le_mono : forall x y, 0 < x -> x <= y -> ln x <= ln y.
Proof.
  intros x y Hx [H|H]; [left; apply ln_increasing; auto | right; subst; reflexivity].
Qed.

Section MW.
Variable K' : nat.                      (** actions 0..K' *)
Variable T : nat.                       (** rounds 0..T-1 *)
Variable l : nat -> nat -> R.           (** l t i, the loss of action i at round t *)
Hypothesis l_range : forall t i, (t < T)%nat -> (i <= K')%nat -> 0 <= l t i <= 1.
Variable beta : R.
Hypothesis beta_range : 0 < beta < 1.

Definition eta : R := ln (/ beta).
Definition cum (t i : nat) : R := ssum t (fun s => l s i).
Definition weight (t i : nat) : R := exp (- eta * cum t i).
Definition total (t : nat) : R := bsum K' (weight t).
Definition prob (t i : nat) : R := weight t i / total t.
(** The learner's expected loss at round t. *)
Definition mix_loss (t : nat) : R := bsum K' (fun i => prob t i * l t i).

Lemma beta_exp : exp (- eta) = beta.
Proof. unfold eta. rewrite ln_Rinv by lra. rewrite Ropp_involutive. apply exp_ln. lra. Qed.

Lemma eta_pos : 0 < eta.
Proof.
  unfold eta. rewrite <- ln_1. apply ln_increasing; [lra|].
  rewrite <- Rinv_1. apply Rinv_lt_contravar; lra.
Qed.

Lemma total_pos : forall t, 0 < total t.
Proof.
  intros t. unfold total. eapply Rlt_le_trans; [apply (exp_pos (- eta * cum t 0))|].
  apply (bsum_ge_elem K' (weight t) 0); [intros; apply Rlt_le, exp_pos | lia].
Qed.

Lemma prob_nonneg : forall t i, 0 <= prob t i.
Proof.
  intros t i. unfold prob, Rdiv. apply Rmult_le_pos; [apply Rlt_le, exp_pos|].
  apply Rlt_le, Rinv_0_lt_compat, total_pos.
Qed.

(** One round: [W_(t+1) <= W_t (1 - (1 - beta) p_t . l_t)]. *)
Lemma total_step : forall t, (t < T)%nat -> total (S t) <= total t * (1 - (1 - beta) * mix_loss t).
Proof.
  intros t Ht. unfold total at 1.
  rewrite (bsum_ext K' (weight (S t)) (fun i => weight t i * exp (- eta * l t i))).
  2: { intros i Hi. unfold weight, cum. simpl ssum. rewrite <- exp_plus. f_equal. ring. }
  apply Rle_trans with (bsum K' (fun i => weight t i * (1 - (1 - beta) * l t i))).
  - apply bsum_le. intros i Hi. apply Rmult_le_compat_l; [apply Rlt_le, exp_pos|].
    rewrite <- beta_exp. apply exp_chord. auto.
  - right. unfold mix_loss, prob.
    rewrite (bsum_ext K' (fun i => weight t i * (1 - (1 - beta) * l t i))
               (fun i => weight t i - (1 - beta) * (weight t i * l t i))) by (intros; ring).
    rewrite bsum_minus, bsum_scal_l.
    rewrite (bsum_ext K' (fun i => weight t i / total t * l t i) (fun i => / total t * (weight t i * l t i)))
      by (intros; unfold Rdiv; ring).
    rewrite bsum_scal_l. fold (total t). pose proof (total_pos t). field. lra.
Qed.

Lemma total_bound : forall n, (n <= T)%nat -> total n <= INR (S K') * exp (- (1 - beta) * ssum n mix_loss).
Proof.
  induction n; intros Hn.
  - simpl ssum. rewrite Rmult_0_r, exp_0, Rmult_1_r. unfold total.
    rewrite (bsum_ext K' (weight 0) (fun _ => 1)) by (intros; unfold weight, cum; simpl; rewrite Rmult_0_r; apply exp_0).
    right. apply bsum_one.
  - eapply Rle_trans; [apply total_step; lia|].
    simpl ssum. replace (- (1 - beta) * (ssum n mix_loss + mix_loss n))
      with (- (1 - beta) * ssum n mix_loss + - ((1 - beta) * mix_loss n)) by ring.
    rewrite exp_plus, <- Rmult_assoc.
    assert (0 <= 1 - (1 - beta) * mix_loss n).
    { (* mix_loss n <= 1 *)
      assert (mix_loss n <= 1).
      { unfold mix_loss. apply Rle_trans with (bsum K' (prob n)).
        - apply bsum_le. intros i Hi. pose proof (l_range n i ltac:(lia) Hi).
          pose proof (prob_nonneg n i).
          nra.
        - right. unfold prob. rewrite (bsum_ext K' _ (fun i => / total n * weight n i)) by (intros; unfold Rdiv; ring).
          rewrite bsum_scal_l. fold (total n). pose proof (total_pos n). field. lra. }
      assert (0 <= mix_loss n).
      { unfold mix_loss. apply bsum_nonneg. intros i Hi. pose proof (l_range n i ltac:(lia) Hi).
        apply Rmult_le_pos; [apply prob_nonneg | lra]. }
      nra. }
    apply Rle_trans with (INR (S K') * exp (- (1 - beta) * ssum n mix_loss) * (1 - (1 - beta) * mix_loss n)).
    + apply Rmult_le_compat_r; auto. apply IHn. lia.
    + apply Rmult_le_compat_l.
      * apply Rmult_le_pos; [apply pos_INR | apply Rlt_le, exp_pos].
      * pose proof (exp_ge_1_plus (- ((1 - beta) * mix_loss n))). lra.
Qed.

(** ** M1: [sum_(t<T) p_t . l_t <= (ln(1/beta) L_T(i) + ln K)/(1 - beta)] for every action i. *)
Theorem multiplicative_weights_bound : forall i, (i <= K')%nat ->
  ssum T mix_loss <= (ln (/ beta) * cum T i + ln (INR (S K'))) / (1 - beta).
Proof.
  intros i Hi.
  assert (Hlow : weight T i <= total T).
  { apply (bsum_ge_elem K' (weight T) i); [intros; apply Rlt_le, exp_pos | exact Hi]. }
  pose proof (total_bound T (le_n T)) as Hup.
  assert (HK : 0 < INR (S K')) by (apply lt_0_INR; lia).
  assert (H : - eta * cum T i <= ln (INR (S K')) - (1 - beta) * ssum T mix_loss).
  { pose proof (ln_le_mono _ _ (exp_pos _) (Rle_trans _ _ _ Hlow Hup)) as H.
    unfold weight in H. rewrite ln_exp, ln_mult, ln_exp in H by (auto; apply exp_pos). lra. }
  fold eta. apply Rmult_le_reg_r with (1 - beta); [lra|].
  unfold Rdiv. rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. lra.
Qed.
End MW.
