(** * Dagger: the distribution-shift bound of DAgger's Lemma 4.1 (proofs/dagger.md item 1,
    refined form; Ross, Gordon & Bagnell 2011)

    Setting of FiniteHorizon.v.  If a Markov policy [pi] dominates [c] times another one [pih]
    action by action ([c pih <= pi], c in [0,1]), their state distributions at step t = k+1 satisfy
      ||d^t_pi - d^t_pih||_1 <= 2 (1 - c^k),
    and the same holds for the averages over steps with k = T - 1.  DAgger's per-step mixture
    [pi_i = beta pi* + (1 - beta) pih_i] dominates [(1 - beta) pih_i], so
      ||d^t_(pi_i) - d^t_(pih_i)||_1 <= 2 (1 - (1 - beta)^(t-1)) <= 2 min(1, (t-1) beta). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon.
Open Scope R_scope.

(** Bernoulli: [1 - (1 - b)^k <= k b] for [b] in [0,1]. *)
Lemma bernoulli_le : forall b k, 0 <= b <= 1 -> 1 - (1 - b) ^ k <= INR k * b.
Proof.
  intros b k Hb. induction k; [simpl; lra|].
  rewrite S_INR. change ((1 - b) ^ S k) with ((1 - b) * (1 - b) ^ k). assert (0 <= (1 - b) ^ k <= 1) by (split; [apply pow_le | apply pow_le_one]; lra).
  nra.
Qed.

Section Shift.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.

Local Notation dist := (dist N A P rho).

(** The l1 distance of two vectors on the states. *)
Definition l1 (x y : vec) : R := bsum N (fun s => Rabs (x s - y s)).

Variables pi pih : nat -> nat -> nat -> R.
Hypothesis pi_pol : mpolicy N A T pi.
Hypothesis pih_pol : mpolicy N A T pih.
Variable c : R.
Hypothesis c_range : 0 <= c <= 1.
Hypothesis dominates : forall k s a, (k < T)%nat -> (s <= N)%nat -> (a <= A s)%nat -> c * pih k s a <= pi k s a.

Lemma dist_scaled_le : forall k, (k <= T)%nat -> forall s, (s <= N)%nat -> c ^ k * dist pih k s <= dist pi k s.
Proof.
  induction k; intros Hk s Hs; [simpl; lra|].
  simpl dist. rewrite <- bsum_scal_l. apply bsum_le. intros s0 Hs0.
  pose proof (dist_nonneg N A P T rho P_nonneg rho_nonneg pih pih_pol k ltac:(lia) s0 Hs0) as Hd.
  destruct (pih_pol k ltac:(lia) s0 Hs0) as [Hph _]. destruct (pi_pol k ltac:(lia) s0 Hs0) as [Hp _].
  assert (H1 : c * bsum (A s0) (fun a => pih k s0 a * P s0 a s) <= bsum (A s0) (fun a => pi k s0 a * P s0 a s)).
  { rewrite <- bsum_scal_l. apply bsum_le. intros a Ha. rewrite <- Rmult_assoc.
    apply Rmult_le_compat_r; [apply P_nonneg; auto | apply dominates; auto; lia]. }
  assert (H0 : 0 <= bsum (A s0) (fun a => pih k s0 a * P s0 a s)).
  { apply bsum_nonneg. intros a Ha. apply Rmult_le_pos; [apply Hph; auto | apply P_nonneg; auto]. }
  pose proof (IHk ltac:(lia) s0 Hs0) as H2.
  assert (0 <= c ^ k) by (apply pow_le; lra).
  replace (c ^ S k * (dist pih k s0 * bsum (A s0) (fun a => pih k s0 a * P s0 a s)))
    with ((c ^ k * dist pih k s0) * (c * bsum (A s0) (fun a => pih k s0 a * P s0 a s))) by (simpl; ring).
  apply Rmult_le_compat; [apply Rmult_le_pos; lra | apply Rmult_le_pos; lra | exact H2 | exact H1].
Qed.

Theorem shift_bound : forall k, (k <= T)%nat -> l1 (dist pi k) (dist pih k) <= 2 * (1 - c ^ k).
Proof.
  intros k Hk. unfold l1.
  assert (Hck : 0 <= c ^ k <= 1) by (split; [apply pow_le | apply pow_le_one]; lra).
  apply Rle_trans with (bsum N (fun s => (dist pi k s - c ^ k * dist pih k s) + (1 - c ^ k) * dist pih k s)).
  - apply bsum_le. intros s Hs. pose proof (dist_scaled_le k Hk s Hs).
    pose proof (dist_nonneg N A P T rho P_nonneg rho_nonneg pih pih_pol k Hk s Hs).
    replace (dist pi k s - dist pih k s) with ((dist pi k s - c ^ k * dist pih k s) - (1 - c ^ k) * dist pih k s) by ring.
    eapply Rle_trans; [apply Rabs_triang|]. rewrite Rabs_Ropp.
    rewrite (Rabs_right (dist pi k s - c ^ k * dist pih k s)) by lra.
    rewrite Rabs_right by (apply Rle_ge, Rmult_le_pos; lra). lra.
  - rewrite bsum_plus, bsum_minus, bsum_scal_l, bsum_scal_l.
    rewrite (dist_mass N A P T rho P_row_sum rho_sum pi pi_pol k Hk).
    rewrite (dist_mass N A P T rho P_row_sum rho_sum pih pih_pol k Hk). lra.
Qed.

(** The averages [d_pi = (1/T) sum_t d^t_pi]: [||d_pi - d_pih||_1 <= 2 (1 - c^(T-1))]. *)
Definition avg_dist (sigma : nat -> nat -> nat -> R) : vec := fun s => ssum T (fun k => dist sigma k s) / INR T.

Theorem avg_shift_bound : (0 < T)%nat -> l1 (avg_dist pi) (avg_dist pih) <= 2 * (1 - c ^ (T - 1)).
Proof.
  intros HT. assert (HTr : 0 < INR T) by (apply lt_0_INR; lia).
  unfold l1, avg_dist.
  apply Rle_trans with (bsum N (fun s => ssum T (fun k => Rabs (dist pi k s - dist pih k s)) / INR T)).
  - apply bsum_le. intros s Hs.
    replace (ssum T (fun k => dist pi k s) / INR T - ssum T (fun k => dist pih k s) / INR T)
      with (ssum T (fun k => dist pi k s - dist pih k s) / INR T)
      by (rewrite (ssum_ext T _ (fun k => dist pi k s + -1 * dist pih k s)) by (intros; ring);
          rewrite ssum_plus, ssum_scal_l; field; lra).
    unfold Rdiv. rewrite Rabs_mult, (Rabs_right (/ INR T)) by (apply Rle_ge, Rlt_le, Rinv_0_lt_compat; lra).
    apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
    clear Hs. generalize T. intros n. induction n; simpl; [rewrite Rabs_R0; lra|].
    eapply Rle_trans; [apply Rabs_triang | lra].
  - (* exchange the sums, bound each step by 2(1 - c^(T-1)) *)
    assert (E : bsum N (fun s => ssum T (fun k => Rabs (dist pi k s - dist pih k s)) / INR T)
                = ssum T (fun k => l1 (dist pi k) (dist pih k)) / INR T).
    { unfold Rdiv. rewrite bsum_scal_r. f_equal. unfold l1. clear HT HTr. generalize T. intros n.
      induction n; simpl; [apply bsum_zero | rewrite <- IHn, <- bsum_plus; reflexivity]. }
    rewrite E.
    apply Rmult_le_reg_r with (INR T); [lra|]. unfold Rdiv. rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra.
    apply Rle_trans with (ssum T (fun _ => 2 * (1 - c ^ (T - 1)))).
    + apply ssum_le. intros k Hk. eapply Rle_trans; [apply shift_bound; lia|].
      apply Rmult_le_compat_l; [lra|].
      replace (T - 1)%nat with (k + (T - 1 - k))%nat by lia. rewrite pow_add.
      assert (0 <= c ^ k <= 1) by (split; [apply pow_le | apply pow_le_one]; lra).
      assert (0 <= c ^ (T - 1 - k) <= 1) by (split; [apply pow_le | apply pow_le_one]; lra).
      nra.
    + right. rewrite ssum_const. ring.
Qed.
End Shift.

(** ** DAgger's per-step mixture [pi_i = beta pi* + (1 - beta) pih_i]. *)
Section Mixture.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.
Variables expert pih : nat -> nat -> nat -> R.
Hypothesis expert_pol : mpolicy N A T expert.
Hypothesis pih_pol : mpolicy N A T pih.
Variable beta : R.
Hypothesis beta_range : 0 <= beta <= 1.

Definition mixture : nat -> nat -> nat -> R := fun k s a => beta * expert k s a + (1 - beta) * pih k s a.

Lemma mixture_pol : mpolicy N A T mixture.
Proof.
  intros k Hk s Hs. destruct (expert_pol k Hk s Hs) as [He He1]. destruct (pih_pol k Hk s Hs) as [Hp Hp1].
  split.
  - intros a Ha. unfold mixture. pose proof (He a Ha). pose proof (Hp a Ha). nra.
  - unfold mixture. rewrite bsum_plus, bsum_scal_l, bsum_scal_l, He1, Hp1. ring.
Qed.

(** Lemma 4.1 (refined): [||d^t_(pi_i) - d^t_(pih_i)||_1 <= 2 (1 - (1 - beta)^(t-1)) <= 2 (t-1) beta]. *)
Theorem dagger_lemma_4_1 : forall k, (k <= T)%nat ->
  l1 N (dist N A P rho mixture k) (dist N A P rho pih k) <= 2 * (1 - (1 - beta) ^ k) /\
  2 * (1 - (1 - beta) ^ k) <= 2 * Rmin 1 (INR k * beta).
Proof.
  intros k Hk. split.
  - apply (shift_bound N A P T rho P_nonneg P_row_sum rho_nonneg rho_sum mixture pih mixture_pol pih_pol (1 - beta));
      [lra | | exact Hk].
    intros j s a Hj Hs Ha. unfold mixture. destruct (expert_pol j Hj s Hs) as [He _]. pose proof (He a Ha). nra.
  - apply Rmult_le_compat_l; [lra|]. apply Rmin_glb.
    + assert (0 <= (1 - beta) ^ k) by (apply pow_le; lra). lra.
    + apply bernoulli_le; auto.
Qed.
(** The averaged form: [||d_(pi_i) - d_(pih_i)||_1 <= 2 (1 - (1 - beta)^(T-1)) <= 2 min(1, T beta)]
    (the crate's [shift] and the mixing term of Theorem 4.1). *)
Theorem dagger_lemma_4_1_avg : (0 < T)%nat ->
  l1 N (avg_dist N A P T rho mixture) (avg_dist N A P T rho pih) <= 2 * (1 - (1 - beta) ^ (T - 1)) /\
  2 * (1 - (1 - beta) ^ (T - 1)) <= 2 * Rmin 1 (INR T * beta).
Proof.
  intros HT. split.
  - apply (avg_shift_bound N A P T rho P_nonneg P_row_sum rho_nonneg rho_sum mixture pih mixture_pol pih_pol (1 - beta));
      [lra | | exact HT].
    intros j s a Hj Hs Ha. unfold mixture. destruct (expert_pol j Hj s Hs) as [He _]. pose proof (He a Ha). nra.
  - apply Rmult_le_compat_l; [lra|]. apply Rmin_glb.
    + assert (0 <= (1 - beta) ^ (T - 1)) by (apply pow_le; lra). lra.
    + eapply Rle_trans; [apply bernoulli_le; auto|]. apply Rmult_le_compat_r; [lra|]. apply le_INR. lia.
Qed.
End Mixture.

(** ** Theorem 4.1's chain (proofs/dagger.md item 2):
    with per-state losses [lossf i s = l(s, pih_i)] in [0, lmax], the own-distribution loss
    [own_i = E_(s ~ d_(pih_i)) l(s, pih_i)] and the online loss [l_i(pih_i) = E_(s ~ d_(pi_i)) l(s, pih_i)]
    (d the step averages, pi_i the per-step mixture), for ANY real M (the crate: M = N eps_N,
    the best policy in hindsight):
      (1/N) sum_i own_i <= gamma_N + eps_N + (2 lmax/N) sum_i min(1, T beta_i),
      gamma_N = (1/N)(sum_i l_i(pih_i) - M),  eps_N = M/N;
    and [sum_i min(1, T beta_i) <= n + T sum_(i >= n) beta_i] for every split n (n_beta in the crate). *)
Section Theorem41.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.
Hypothesis T_pos : (0 < T)%nat.
Variable expert : nat -> nat -> nat -> R.
Hypothesis expert_pol : mpolicy N A T expert.
Variable Nit : nat.
Hypothesis Nit_pos : (0 < Nit)%nat.
Variable pih : nat -> nat -> nat -> nat -> R.
Hypothesis pih_pol : forall i, mpolicy N A T (pih i).
Variable beta : nat -> R.
Hypothesis beta_range : forall i, 0 <= beta i <= 1.
Variable lossf : nat -> vec.
Variable lmax : R.
Hypothesis loss_range : forall i s, (s <= N)%nat -> 0 <= lossf i s <= lmax.

Local Notation avg := (avg_dist N A P T rho).
Definition own (i : nat) : R := bsum N (fun s => avg (pih i) s * lossf i s).
Definition online (i : nat) : R := bsum N (fun s => avg (mixture expert (pih i) (beta i)) s * lossf i s).

Lemma own_le_online : forall i, own i <= online i + 2 * lmax * Rmin 1 (INR T * beta i).
Proof.
  intros i. unfold own, online.
  destruct (dagger_lemma_4_1_avg N A P T rho P_nonneg P_row_sum rho_nonneg rho_sum expert (pih i)
              expert_pol (pih_pol i) (beta i) (beta_range i) T_pos) as [H1 H2].
  assert (Hl : bsum N (fun s => avg (pih i) s * lossf i s) - bsum N (fun s => avg (mixture expert (pih i) (beta i)) s * lossf i s)
               <= lmax * l1 N (avg (mixture expert (pih i) (beta i))) (avg (pih i))).
  { rewrite <- bsum_minus. unfold l1. rewrite <- bsum_scal_l. apply bsum_le. intros s Hs.
    destruct (loss_range i s Hs) as [L0 L1].
    replace (avg (pih i) s * lossf i s - avg (mixture expert (pih i) (beta i)) s * lossf i s)
      with (- (avg (mixture expert (pih i) (beta i)) s - avg (pih i) s) * lossf i s) by ring.
    eapply Rle_trans; [apply Rle_abs|]. rewrite Rabs_mult, Rabs_Ropp, (Rabs_right (lossf i s)) by lra.
    rewrite Rmult_comm. apply Rmult_le_compat_r; [apply Rabs_pos | lra]. }
  assert (0 <= lmax) by (destruct (loss_range i 0%nat ltac:(lia)); lra).
  assert (lmax * l1 N (avg (mixture expert (pih i) (beta i))) (avg (pih i)) <= lmax * (2 * Rmin 1 (INR T * beta i)))
    by (apply Rmult_le_compat_l; lra).
  lra.
Qed.

Theorem dagger_theorem_4_1 : forall M,
  ssum Nit own / INR Nit <=
  (ssum Nit online - M) / INR Nit + M / INR Nit + 2 * lmax * ssum Nit (fun i => Rmin 1 (INR T * beta i)) / INR Nit.
Proof.
  intros M. assert (HN : 0 < INR Nit) by (apply lt_0_INR; lia).
  assert (H : ssum Nit own <= ssum Nit online + 2 * lmax * ssum Nit (fun i => Rmin 1 (INR T * beta i))).
  { rewrite <- ssum_scal_l, <- ssum_plus. apply ssum_le. intros i Hi. apply own_le_online. }
  apply Rmult_le_reg_r with (INR Nit); [lra|].
  replace ((ssum Nit online - M) / INR Nit + M / INR Nit + 2 * lmax * ssum Nit (fun i => Rmin 1 (INR T * beta i)) / INR Nit)
    with ((ssum Nit online + 2 * lmax * ssum Nit (fun i => Rmin 1 (INR T * beta i))) / INR Nit) by (field; lra).
  unfold Rdiv. rewrite !Rmult_assoc, !Rinv_l, !Rmult_1_r by lra. lra.
Qed.

End Theorem41.

(** The mixing sum with a split at any n (the crate splits at n_beta):
    [sum_(i<Nit) min(1, T beta_i) <= n + T sum_(n <= i < Nit) beta_i]. *)
Lemma mixing_split : forall (b : nat -> R) (t : R) m n, (n <= m)%nat ->
  ssum m (fun i => Rmin 1 (t * b i)) <= INR n + t * (ssum m b - ssum n b).
Proof.
  intros b t m. induction m as [|m IH]; intros n Hn.
  - replace n with 0%nat by lia. simpl. lra.
  - destruct (Nat.eq_dec n (S m)) as [->|Hne].
    + rewrite Rminus_diag_eq by reflexivity. rewrite Rmult_0_r, Rplus_0_r.
      eapply Rle_trans; [apply (ssum_le (S m) _ (fun _ => 1)); intros; apply Rmin_l|].
      rewrite ssum_const. lra.
    + change (ssum (S m) (fun i => Rmin 1 (t * b i))) with (ssum m (fun i => Rmin 1 (t * b i)) + Rmin 1 (t * b m)).
      change (ssum (S m) b) with (ssum m b + b m).
      specialize (IH n ltac:(lia)).
      assert (Rmin 1 (t * b m) <= t * b m) by apply Rmin_r. lra.
Qed.
