(** * Aggrevate: AggreVaTe's identity (proofs/aggrevate.md item 1, beta_i = 0)

    Setting of FiniteHorizon.v, reference policy E (any Markov policy), iterates [pih i]
    (i < N, any Markov policies, however chosen).  With the cost-sensitive losses
      l_i(pi) = (1/T) sum_t E_(s ~ d^t_(pih i)) sum_a pi_t(a|s) Q^E_t(s,a),
      b_i = (1/T) sum_t E_(s ~ d^t_(pih i)) V^E_t(s),  m_i = (1/T) sum_t E_(s ~ d^t_(pih i)) min_a Q^E_t(s,a),
    and ANY real [M] (in the crate M = min_pi sum_i l_i(pi), the best policy in hindsight):
      (1/N) sum_i J(pih i) - J(E) = T eps_regret + T g,
      eps_regret = (1/N)(sum_i l_i(pih i) - M),  g = (1/N)(M - sum_i b_i) <= (1/N)(M - sum_i m_i) = eps_class. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon SpanContraction Simulation Dagger.
Open Scope R_scope.

Section Aggrevate.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable C : nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Variable E : nat -> nat -> nat -> R.
Hypothesis E_pol : mpolicy N A T E.
Variable Nit : nat.                                  (** number of rounds *)
Variable pih : nat -> nat -> nat -> nat -> R.        (** pih i k s a *)
Hypothesis pih_pol : forall i, (i < Nit)%nat -> mpolicy N A T (pih i).

Local Notation dist := (dist N A P rho).
Local Notation J := (J N A P C T rho).
Local Notation QE := (QE N A P C T).
Local Notation VE := (VE N A P C T).

Definition loss (i : nat) (pi : nat -> nat -> nat -> R) : R :=
  ssum T (fun k => bsum N (fun s => dist (pih i) k s * bsum (A s) (fun a => pi k s a * QE E k s a))) / INR T.
Definition base (i : nat) : R :=
  ssum T (fun k => bsum N (fun s => dist (pih i) k s * VE E k s)) / INR T.
Definition minq (i : nat) : R :=
  ssum T (fun k => bsum N (fun s => dist (pih i) k s * bmin (A s) (QE E k s))) / INR T.

(** Per round: [J(pih i) - J(E) = T (l_i(pih i) - b_i)] (the performance difference lemma). *)
Lemma round_identity : (0 < T)%nat -> forall i, (i < Nit)%nat -> J (pih i) - J E = INR T * (loss i (pih i) - base i).
Proof.
  intros HT i Hi. assert (0 < INR T) by (apply lt_0_INR; lia).
  rewrite (performance_difference_finite N A P C T rho (pih i) E (pih_pol i Hi) E_pol).
  unfold loss, base. replace (INR T * (_ / INR T - _ / INR T))
    with (ssum T (fun k => bsum N (fun s => dist (pih i) k s * bsum (A s) (fun a => pih i k s a * QE E k s a)))
          - ssum T (fun k => bsum N (fun s => dist (pih i) k s * VE E k s))) by (field; lra).
  rewrite (ssum_ext T _ (fun k => bsum N (fun s => dist (pih i) k s * bsum (A s) (fun a => pih i k s a * QE E k s a))
                                  + -1 * bsum N (fun s => dist (pih i) k s * VE E k s))).
  - rewrite ssum_plus, ssum_scal_l. ring.
  - intros k Hk. rewrite <- bsum_scal_l, <- bsum_plus. apply bsum_ext. intros s Hs.
    destruct (pih_pol i Hi k Hk s Hs) as [_ H1]. unfold AE.
    rewrite (bsum_ext (A s) _ (fun a => pih i k s a * QE E k s a - pih i k s a * VE E k s)) by (intros; ring).
    rewrite bsum_minus, bsum_scal_r, H1. ring.
Qed.

Theorem aggrevate_identity : (0 < T)%nat -> (0 < Nit)%nat -> forall M,
  ssum Nit (fun i => J (pih i)) / INR Nit - J E =
  INR T * ((ssum Nit (fun i => loss i (pih i)) - M) / INR Nit) + INR T * ((M - ssum Nit base) / INR Nit).
Proof.
  intros HT HN M. assert (0 < INR Nit) by (apply lt_0_INR; lia).
  assert (Hs : ssum Nit (fun i => J (pih i)) = ssum Nit (fun i => J E + INR T * (loss i (pih i) - base i))).
  { apply ssum_ext. intros i Hi. rewrite <- (round_identity HT i Hi). ring. }
  rewrite Hs.
  rewrite (ssum_ext Nit _ (fun i => J E + (INR T * loss i (pih i) + -1 * (INR T * base i)))) by (intros; ring).
  rewrite ssum_plus, ssum_plus, ssum_scal_l, ssum_scal_l, ssum_scal_l, ssum_const. field. lra.
Qed.

(** [g <= eps_class]: the expert's cost-to-go is an average of its Q, so at least the minimum. *)
Theorem aggrevate_class_gap_le : forall M, (0 < Nit)%nat ->
  (M - ssum Nit base) / INR Nit <= (M - ssum Nit minq) / INR Nit.
Proof.
  intros M HN. assert (0 < INR Nit) by (apply lt_0_INR; lia).
  unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
  cut (ssum Nit minq <= ssum Nit base); [lra|].
  apply ssum_le. intros i Hi. unfold minq, base. destruct (Nat.eq_dec T 0) as [->|HT].
  - simpl. lra.
  - unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat, lt_0_INR; lia|].
    apply ssum_le. intros k Hk. apply bsum_le. intros s Hs. apply Rmult_le_compat_l.
    + eapply dist_nonneg; eauto. lia.
    + rewrite VE_step by auto. destruct (E_pol k Hk s Hs) as [He H1]. apply convex_ge_bmin; auto.
Qed.
End Aggrevate.

(** ** Item 2 (general beta): rolling in the per-step mixtures [pi_i = beta_i E + (1 - beta_i) pih_i]
    (the losses and baselines are then measured on [d_(pi_i)]), with [A_max] bounding
    [|A^E_t(s,a)|]:
      (1/N) sum_i J(pih i) - J(E) <= T eps_regret + T g + (2 T A_max/N) sum_i min(1, T beta_i). *)
Section AggrevateMixing.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable C : nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.
Hypothesis T_pos : (0 < T)%nat.
Variable E : nat -> nat -> nat -> R.
Hypothesis E_pol : mpolicy N A T E.
Variable Nit : nat.
Hypothesis Nit_pos : (0 < Nit)%nat.
Variable pih : nat -> nat -> nat -> nat -> R.
Hypothesis pih_pol : forall i, mpolicy N A T (pih i).
Variable beta : nat -> R.
Hypothesis beta_range : forall i, 0 <= beta i <= 1.
Variable Amax : R.
Hypothesis Amax_bound : forall k s a, (k < T)%nat -> (s <= N)%nat -> (a <= A s)%nat -> Rabs (AE N A P C T E k s a) <= Amax.

Local Notation dist := (dist N A P rho).
Local Notation J := (J N A P C T rho).
Local Notation QE := (QE N A P C T).
Local Notation VE := (VE N A P C T).
Let mix i := mixture E (pih i) (beta i).

Definition mloss (i : nat) : R :=
  ssum T (fun k => bsum N (fun s => dist (mix i) k s * bsum (A s) (fun a => pih i k s a * QE E k s a))) / INR T.
Definition mbase (i : nat) : R :=
  ssum T (fun k => bsum N (fun s => dist (mix i) k s * VE E k s)) / INR T.

(** The per-state average advantage of [pih i] at step k. *)
Definition adv (i k s : nat) : R := bsum (A s) (fun a => pih i k s a * AE N A P C T E k s a).

Lemma adv_bound : forall i k s, (k < T)%nat -> (s <= N)%nat -> Rabs (adv i k s) <= Amax.
Proof.
  intros i k s Hk Hs. unfold adv. destruct (pih_pol i k Hk s Hs) as [Hp H1].
  apply convex_abs_le; auto.
Qed.

(** [sum_k E_D[sum_a pi Q^E] - sum_k E_D[V^E] = sum_k E_D[adv]] for any state weights D. *)
Lemma split_adv : forall i (D : nat -> vec),
  ssum T (fun k => bsum N (fun s => D k s * bsum (A s) (fun a => pih i k s a * QE E k s a)))
  - ssum T (fun k => bsum N (fun s => D k s * VE E k s))
  = ssum T (fun k => bsum N (fun s => D k s * adv i k s)).
Proof.
  intros i D.
  rewrite (ssum_ext T (fun k => bsum N (fun s => D k s * adv i k s))
             (fun k => bsum N (fun s => D k s * bsum (A s) (fun a => pih i k s a * QE E k s a))
                       + -1 * bsum N (fun s => D k s * VE E k s))).
  - rewrite ssum_plus, ssum_scal_l. ring.
  - intros k Hk. rewrite <- bsum_scal_l, <- bsum_plus. apply bsum_ext. intros s Hs.
    destruct (pih_pol i k Hk s Hs) as [_ H1]. unfold adv, AE.
    rewrite (bsum_ext (A s) _ (fun a => pih i k s a * QE E k s a - pih i k s a * VE E k s)) by (intros; ring).
    rewrite bsum_minus, bsum_scal_r, H1. ring.
Qed.

Lemma Amax_nonneg : 0 <= Amax.
Proof. eapply Rle_trans; [apply Rabs_pos | apply (Amax_bound 0 0 0); lia]. Qed.

Lemma round_bound : forall i,
  J (pih i) - J E <= INR T * (mloss i - mbase i) + 2 * INR T * Amax * Rmin 1 (INR T * beta i).
Proof.
  intros i. assert (HT : 0 < INR T) by (apply lt_0_INR; lia).
  rewrite (performance_difference_finite N A P C T rho (pih i) E (pih_pol i) E_pol).
  replace (INR T * (mloss i - mbase i))
    with (ssum T (fun k => bsum N (fun s => dist (mix i) k s * adv i k s)))
    by (unfold mloss, mbase; rewrite <- split_adv; field; lra).
  assert (H : forall k, (k < T)%nat ->
     bsum N (fun s => dist (pih i) k s * adv i k s) - bsum N (fun s => dist (mix i) k s * adv i k s)
     <= 2 * Amax * Rmin 1 (INR T * beta i)).
  { intros k Hk. rewrite <- bsum_minus.
    apply Rle_trans with (Amax * l1 N (dist (mix i) k) (dist (pih i) k)).
    - unfold l1. rewrite <- bsum_scal_l. apply bsum_le. intros s Hs.
      replace (dist (pih i) k s * adv i k s - dist (mix i) k s * adv i k s)
        with (- (dist (mix i) k s - dist (pih i) k s) * adv i k s) by ring.
      eapply Rle_trans; [apply Rle_abs|]. rewrite Rabs_mult, Rabs_Ropp, Rmult_comm.
      apply Rmult_le_compat_r; [apply Rabs_pos | apply adv_bound; auto].
    - destruct (dagger_lemma_4_1 N A P T rho P_nonneg P_row_sum rho_nonneg rho_sum E (pih i) E_pol (pih_pol i)
                  (beta i) (beta_range i) k ltac:(lia)) as [H1 H2].
      assert (Rmin 1 (INR k * beta i) <= Rmin 1 (INR T * beta i)).
      { apply Rmin_glb; [apply Rmin_l|]. eapply Rle_trans; [apply Rmin_r|].
        apply Rmult_le_compat_r; [apply beta_range | apply le_INR; lia]. }
      pose proof Amax_nonneg. unfold mix.
      assert (Amax * l1 N (dist (mixture E (pih i) (beta i)) k) (dist (pih i) k) <= Amax * (2 * Rmin 1 (INR k * beta i)))
        by (apply Rmult_le_compat_l; lra).
      nra. }
  assert (Hs : ssum T (fun k => bsum N (fun s => dist (pih i) k s * adv i k s))
               <= ssum T (fun k => bsum N (fun s => dist (mix i) k s * adv i k s) + 2 * Amax * Rmin 1 (INR T * beta i))).
  { apply ssum_le. intros k Hk. specialize (H k Hk). lra. }
  rewrite ssum_plus, ssum_const in Hs.
  apply Rle_trans with (ssum T (fun k => bsum N (fun s => dist (pih i) k s * adv i k s))); [right; reflexivity|].
  lra.
Qed.

Theorem aggrevate_mixing_bound : forall M,
  ssum Nit (fun i => J (pih i)) / INR Nit - J E <=
  INR T * ((ssum Nit mloss - M) / INR Nit) + INR T * ((M - ssum Nit mbase) / INR Nit)
  + 2 * INR T * Amax * ssum Nit (fun i => Rmin 1 (INR T * beta i)) / INR Nit.
Proof.
  intros M. assert (HN : 0 < INR Nit) by (apply lt_0_INR; lia).
  set (m := fun i => Rmin 1 (INR T * beta i)).
  assert (H : ssum Nit (fun i => J (pih i)) <=
              ssum Nit (fun i => J E + (INR T * mloss i + (- INR T * mbase i + 2 * INR T * Amax * m i)))).
  { apply ssum_le. intros i Hi. pose proof (round_bound i). unfold m. lra. }
  assert (E1 : ssum Nit (fun i => J E + (INR T * mloss i + (- INR T * mbase i + 2 * INR T * Amax * m i)))
               = INR Nit * J E + INR T * ssum Nit mloss - INR T * ssum Nit mbase + 2 * INR T * Amax * ssum Nit m).
  { rewrite !ssum_plus, !ssum_scal_l, ssum_const. ring. }
  rewrite E1 in H.
  apply Rmult_le_reg_r with (INR Nit); [lra|].
  replace ((ssum Nit (fun i => J (pih i)) / INR Nit - J E) * INR Nit)
    with (ssum Nit (fun i => J (pih i)) - INR Nit * J E) by (field; lra).
  replace ((INR T * ((ssum Nit mloss - M) / INR Nit) + INR T * ((M - ssum Nit mbase) / INR Nit)
            + 2 * INR T * Amax * ssum Nit m / INR Nit) * INR Nit)
    with (INR T * ssum Nit mloss - INR T * ssum Nit mbase + 2 * INR T * Amax * ssum Nit m)
    by (field; lra).
  lra.
Qed.
End AggrevateMixing.
