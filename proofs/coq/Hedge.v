(** * Hedge: Hoeffding's lemma (two-point form) and Hedge's regret bound
    (proofs/hedge.md, H1 for losses in [0, B] and its tuned corollary B sqrt((T/2) ln K))

    Coquelicot is used only for [auto_derive] (derivatives) in the proof of Hoeffding's lemma;
    the mean value theorem is the standard library's [MVT_cor2]. *)

From Coq Require Import Reals Lra Lia.
Local Set Warnings "-ambiguous-paths".
From Coquelicot Require Import Coquelicot.
From Apprentice Require Import Prelim FiniteHorizon MultiplicativeWeights.
Open Scope R_scope.

(** ** Hoeffding's lemma for a variable with values in [0,1] and mean mu, after the chord
    bound: [1 - mu + mu e^(-s) <= exp(- s mu + s^2/8)] for [s >= 0]. *)
Section Hoeffding.
Variable mu : R.
Hypothesis mu_range : 0 <= mu <= 1.

Definition gmu (s : R) : R := 1 - mu + mu * exp (- s).
Definition q (s : R) : R := mu * exp (- s) / (1 - mu + mu * exp (- s)).
(** [F s = s^2/8 - s mu - ln(gmu s)], its first and second derivatives. *)
Definition F (s : R) : R := s * s / 8 - s * mu - ln (1 - mu + mu * exp (- s)).
Definition F1 (s : R) : R := s / 4 - mu + q s.
Definition F2 (s : R) : R := 1 / 4 - q s * (1 - q s).

Lemma gmu_pos : forall s, 0 < 1 - mu + mu * exp (- s).
Proof.
  intros s. pose proof (exp_pos (- s)). destruct (Req_dec mu 0) as [->|H0].
  - lra.
  - assert (0 < mu) by lra. assert (0 < mu * exp (- s)) by (apply Rmult_lt_0_compat; lra). lra.
Qed.

Lemma q_range : forall s, 0 <= q s <= 1.
Proof.
  intros s. unfold q. pose proof (gmu_pos s). pose proof (exp_pos (- s)).
  assert (0 <= mu * exp (- s)) by (apply Rmult_le_pos; lra).
  split.
  - apply Rmult_le_pos; [lra | apply Rlt_le, Rinv_0_lt_compat; lra].
  - apply Rmult_le_reg_r with (1 - mu + mu * exp (- s)); [lra|]. unfold Rdiv.
    rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. lra.
Qed.

Lemma F_deriv : forall s, is_derive F s (F1 s).
Proof.
  intros s. unfold F, F1, q. pose proof (gmu_pos s). auto_derive.
  - lra.
  - field. lra.
Qed.

Lemma F1_deriv : forall s, is_derive F1 s (F2 s).
Proof.
  intros s. unfold F1, F2, q. pose proof (gmu_pos s). auto_derive.
  - lra.
  - field. apply Rgt_not_eq. exact H.
Qed.

Lemma F2_nonneg : forall s, 0 <= F2 s.
Proof. intros s. unfold F2. pose proof (Rle_0_sqr (q s - 1 / 2)). unfold Rsqr in H. nra. Qed.

Lemma F1_zero : F1 0 = 0.
Proof.
  unfold F1, q. rewrite Ropp_0, exp_0. replace (1 - mu + mu * 1) with 1 by ring. field.
Qed.

Lemma F_zero : F 0 = 0.
Proof.
  unfold F. rewrite Ropp_0, exp_0. replace (1 - mu + mu * 1) with 1 by ring. rewrite ln_1. field.
Qed.

Lemma F1_nonneg : forall s, 0 <= s -> 0 <= F1 s.
Proof.
  intros s [Hs|<-].
  - destruct (MVT_cor2 F1 F2 0 s Hs) as [c [Hc _]].
    + intros c _. apply is_derive_Reals, F1_deriv.
    + pose proof F1_zero. pose proof (F2_nonneg c). nra.
  - rewrite F1_zero. lra.
Qed.

Lemma F_nonneg : forall s, 0 <= s -> 0 <= F s.
Proof.
  intros s [Hs|<-].
  - destruct (MVT_cor2 F F1 0 s Hs) as [c [Hc Hcr]].
    + intros c _. apply is_derive_Reals, F_deriv.
    + pose proof F_zero. pose proof (F1_nonneg c ltac:(lra)). nra.
  - rewrite F_zero. lra.
Qed.

Theorem hoeffding_two_point : forall s, 0 <= s ->
  1 - mu + mu * exp (- s) <= exp (- s * mu + s * s / 8).
Proof.
  intros s Hs. pose proof (F_nonneg s Hs). unfold F in H. pose proof (gmu_pos s).
  rewrite <- (exp_ln (1 - mu + mu * exp (- s))) at 1 by lra.
  destruct (Req_dec (ln (1 - mu + mu * exp (- s))) (- s * mu + s * s / 8)) as [E|Hne].
  - rewrite E. lra.
  - left. apply exp_increasing. lra.
Qed.
End Hoeffding.

(** ** Hedge with a constant rate eta > 0 on losses in [0, B] *)
Section Hedge.
Variable K' : nat.                      (** actions 0..K', K = K'+1 *)
Variable T : nat.                       (** rounds 0..T-1 *)
Variable B : R.
Hypothesis B_pos : 0 < B.
Variable l : nat -> nat -> R.           (** l t i, any (adaptive) sequence *)
Hypothesis l_range : forall t i, (t < T)%nat -> (i <= K')%nat -> 0 <= l t i <= B.
Variable eta : R.
Hypothesis eta_pos : 0 < eta.

Definition hcum (t i : nat) : R := ssum t (fun s => l s i).
Definition hweight (t i : nat) : R := exp (- eta * hcum t i).
Definition htotal (t : nat) : R := bsum K' (hweight t).
(** Hedge's distribution [p_t(i) = exp(-eta L_(t-1,i)) / sum_j exp(-eta L_(t-1,j))]. *)
Definition hprob (t i : nat) : R := hweight t i / htotal t.
Definition hmix (t : nat) : R := bsum K' (fun i => hprob t i * l t i).

Lemma htotal_pos : forall t, 0 < htotal t.
Proof.
  intros t. unfold htotal. eapply Rlt_le_trans; [apply (exp_pos (- eta * hcum t 0))|].
  apply (bsum_ge_elem K' (hweight t) 0); [intros; apply Rlt_le, exp_pos | lia].
Qed.

Lemma hprob_nonneg : forall t i, 0 <= hprob t i.
Proof.
  intros t i. unfold hprob, Rdiv. apply Rmult_le_pos; [apply Rlt_le, exp_pos|].
  apply Rlt_le, Rinv_0_lt_compat, htotal_pos.
Qed.

Lemma hprob_sum : forall t, bsum K' (hprob t) = 1.
Proof.
  intros t. unfold hprob. rewrite (bsum_ext K' _ (fun i => / htotal t * hweight t i)) by (intros; unfold Rdiv; ring).
  rewrite bsum_scal_l. fold (htotal t). pose proof (htotal_pos t). field. lra.
Qed.

Lemma hmix_range : forall t, (t < T)%nat -> 0 <= hmix t <= B.
Proof.
  intros t Ht. unfold hmix. split.
  - apply bsum_nonneg. intros i Hi. pose proof (l_range t i Ht Hi). apply Rmult_le_pos; [apply hprob_nonneg | lra].
  - rewrite <- (Rmult_1_l B), <- (hprob_sum t), <- bsum_scal_r. apply bsum_le. intros i Hi.
    pose proof (l_range t i Ht Hi). pose proof (hprob_nonneg t i). apply Rmult_le_compat_l; lra.
Qed.

(** One round: [W_(t+1) <= W_t exp(-eta p_t.l_t + eta^2 B^2/8)] (chord, then Hoeffding). *)
Lemma htotal_step : forall t, (t < T)%nat ->
  htotal (S t) <= htotal t * exp (- eta * hmix t + eta * eta * (B * B) / 8).
Proof.
  intros t Ht. unfold htotal at 1.
  rewrite (bsum_ext K' (hweight (S t)) (fun i => hweight t i * exp (- (eta * B) * (l t i / B)))).
  2: { intros i Hi. unfold hweight, hcum. simpl ssum. rewrite <- exp_plus. f_equal. field. lra. }
  apply Rle_trans with (bsum K' (fun i => hweight t i * (1 - (1 - exp (- (eta * B))) * (l t i / B)))).
  - apply bsum_le. intros i Hi. apply Rmult_le_compat_l; [apply Rlt_le, exp_pos|].
    apply exp_chord. pose proof (l_range t i Ht Hi). split.
    + apply Rmult_le_pos; [lra | apply Rlt_le, Rinv_0_lt_compat; lra].
    + apply Rmult_le_reg_r with B; [lra|]. unfold Rdiv. rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. lra.
  - set (mu := hmix t / B).
    assert (Hmu : 0 <= mu <= 1).
    { pose proof (hmix_range t Ht). unfold mu. split.
      - apply Rmult_le_pos; [lra | apply Rlt_le, Rinv_0_lt_compat; lra].
      - apply Rmult_le_reg_r with B; [lra|]. unfold Rdiv. rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. lra. }
    assert (E : bsum K' (fun i => hweight t i * (1 - (1 - exp (- (eta * B))) * (l t i / B)))
                = htotal t * (1 - mu + mu * exp (- (eta * B)))).
    { rewrite (bsum_ext K' _ (fun i => hweight t i - (1 - exp (- (eta * B))) / B * (hweight t i * l t i)))
        by (intros; field; lra).
      rewrite bsum_minus, bsum_scal_l. fold (htotal t).
      replace (bsum K' (fun i => hweight t i * l t i)) with (htotal t * hmix t).
      - unfold mu. field. lra.
      - unfold hmix, hprob. rewrite <- bsum_scal_l. apply bsum_ext. intros. pose proof (htotal_pos t). field. lra. }
    rewrite E. apply Rmult_le_compat_l; [apply Rlt_le, htotal_pos|].
    eapply Rle_trans; [apply (hoeffding_two_point mu Hmu (eta * B)); nra|].
    right. f_equal. unfold mu. field. lra.
Qed.

Lemma htotal_bound : forall n, (n <= T)%nat ->
  htotal n <= INR (S K') * exp (- eta * ssum n hmix + INR n * (eta * eta * (B * B) / 8)).
Proof.
  induction n; intros Hn.
  - simpl ssum. simpl INR. rewrite Rmult_0_r, Rmult_0_l, Rplus_0_r, exp_0, Rmult_1_r. unfold htotal.
    rewrite (bsum_ext K' (hweight 0) (fun _ => 1)) by (intros; unfold hweight, hcum; simpl; rewrite Rmult_0_r; apply exp_0).
    right. apply bsum_one.
  - eapply Rle_trans; [apply htotal_step; lia|].
    eapply Rle_trans; [apply Rmult_le_compat_r; [apply Rlt_le, exp_pos | apply IHn; lia]|].
    right. rewrite Rmult_assoc, <- exp_plus. f_equal. f_equal. simpl ssum. rewrite S_INR. ring.
Qed.

(** ** H1 (losses in [0, B]): [sum_t p_t.l_t - L_T(i) <= ln K/eta + eta T B^2/8] for every i. *)
Theorem hedge_regret_bound : forall i, (i <= K')%nat ->
  ssum T hmix - hcum T i <= ln (INR (S K')) / eta + eta * INR T * (B * B) / 8.
Proof.
  intros i Hi.
  assert (Hlow : hweight T i <= htotal T).
  { apply (bsum_ge_elem K' (hweight T) i); [intros; apply Rlt_le, exp_pos | exact Hi]. }
  pose proof (htotal_bound T (le_n T)) as Hup.
  assert (HK : 0 < INR (S K')) by (apply lt_0_INR; lia).
  assert (H : - eta * hcum T i <= ln (INR (S K')) + (- eta * ssum T hmix + INR T * (eta * eta * (B * B) / 8))).
  { pose proof (ln_le_mono _ _ (exp_pos _) (Rle_trans _ _ _ Hlow Hup)) as H.
    unfold hweight in H. rewrite ln_exp, ln_mult, ln_exp in H by (auto; apply exp_pos). exact H. }
  apply Rmult_le_reg_l with eta; [lra|].
  replace (eta * (ln (INR (S K')) / eta + eta * INR T * (B * B) / 8))
    with (ln (INR (S K')) + INR T * (eta * eta * (B * B) / 8)) by (field; lra).
  lra.
Qed.
End Hedge.

(** ** The tuned corollary: with [eta = sqrt(8 ln K/T)/B] (K >= 2, T >= 1),
    [regret <= B sqrt((T/2) ln K)]. *)
Theorem hedge_tuned_regret : forall K' T B l i, (1 <= K')%nat -> (1 <= T)%nat -> 0 < B ->
  (forall t j, (t < T)%nat -> (j <= K')%nat -> 0 <= l t j <= B) -> (i <= K')%nat ->
  let eta := sqrt (8 * ln (INR (S K')) / INR T) / B in
  ssum T (hmix K' l eta) - hcum l T i <= B * sqrt (INR T / 2 * ln (INR (S K'))).
Proof.
  intros K' T B l i HK HT HB Hl Hi eta.
  assert (HlnK : 0 < ln (INR (S K'))).
  { rewrite <- ln_1. apply ln_increasing; [lra|]. replace 1 with (INR 1) by reflexivity. apply lt_INR. lia. }
  assert (HTp : 0 < INR T) by (apply lt_0_INR; lia).
  set (a := sqrt (8 * ln (INR (S K')) / INR T)).
  assert (Ha : 0 < a) by (apply sqrt_lt_R0; apply Rdiv_lt_0_compat; lra).
  assert (Ha2 : a * a = 8 * ln (INR (S K')) / INR T) by (apply sqrt_sqrt; apply Rlt_le, Rdiv_lt_0_compat; lra).
  assert (Heta : 0 < eta) by (unfold eta; fold a; apply Rdiv_lt_0_compat; lra).
  eapply Rle_trans; [apply (hedge_regret_bound K' T B HB l Hl eta Heta i Hi)|].
  assert (E1 : sqrt (INR T / 2 * ln (INR (S K'))) = a * INR T / 4).
  { replace (INR T / 2 * ln (INR (S K'))) with ((a * INR T / 4) * (a * INR T / 4)).
    - apply sqrt_square. apply Rlt_le, Rdiv_lt_0_compat; [apply Rmult_lt_0_compat; lra | lra].
    - assert (HlnK' : ln (INR (S K')) = a * a * INR T / 8)
        by (rewrite Ha2; field; apply Rgt_not_eq; exact HTp).
      rewrite HlnK'. field. }
  rewrite E1. unfold eta. fold a.
  replace (ln (INR (S K'))) with (a * a * INR T / 8) by (rewrite Ha2; field; apply Rgt_not_eq; exact HTp).
  right. field; repeat split; apply Rgt_not_eq; assumption.
Qed.
