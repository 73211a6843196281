(** * Imitation: behaviour cloning's T^2 bound and Forward Training's uT bound
    (proofs/behaviour_cloning.md, proofs/forward_training.md; Ross & Bagnell 2010)

    Setting of FiniteHorizon.v: horizon T, costs C minimised, start distribution rho, a
    deterministic Markov expert [d k s] (its stochastic form is [det d]), and any Markov learner
    [pi] (stationary or not, stochastic allowed).  The 0-1 disagreement at step k+1 is
    [err k s = 1 - pi_k(d_k(s) | s)] (the crate's e_{pi_t}(s)). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon.
Open Scope R_scope.

(** Splitting a policy average at one action [i]:
    [sum_a w_a f_a = w_i f_i + sum_a (1 - [a = i]) w_a f_a]. *)
Lemma bsum_split_at : forall k i (w f : nat -> R), (i <= k)%nat ->
  bsum k (fun a => w a * f a) = w i * f i + bsum k (fun a => (1 - ind i a) * (w a * f a)).
Proof.
  intros k i w f Hi.
  rewrite <- (bsum_ind k i (fun a => w a * f a)) by auto.
  rewrite <- bsum_plus. apply bsum_ext. intros; ring.
Qed.

Lemma bsum_off_action : forall k i (w : nat -> R), (i <= k)%nat -> bsum k w = 1 ->
  bsum k (fun a => (1 - ind i a) * w a) = 1 - w i.
Proof.
  intros k i w Hi H1.
  rewrite (bsum_ext k _ (fun a => w a - ind i a * w a)) by (intros; ring).
  rewrite bsum_minus, H1, bsum_ind by auto. reflexivity.
Qed.

Section Imitation.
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

Variable d : nat -> nat -> nat.          (** the deterministic expert pi* *)
Hypothesis d_det : mdet N A T d.
Variable pi : nat -> nat -> nat -> R.    (** the learner *)
Hypothesis pi_pol : mpolicy N A T pi.

Local Notation dist := (dist N A P rho).
Local Notation J := (J N A P C T rho).
Local Notation stepcost := (stepcost N A P C rho).
Local Notation AE := (AE N A P C T).

(** The 0-1 disagreement and the two error measures. *)
Definition err (k s : nat) : R := 1 - pi k s (d k s).
(** BC's eps_t: measured on the EXPERT's distribution d^t_(pi^* ). *)
Definition eps_expert (k : nat) : R := bsum N (fun s => dist (det d) k s * err k s).
(** Forward Training's eps_t: measured on the learner's OWN distribution d^t_pi. *)
Definition eps_own (k : nat) : R := bsum N (fun s => dist pi k s * err k s).

Lemma pi_expert_range : forall k s, (k < T)%nat -> (s <= N)%nat -> 0 <= pi k s (d k s) <= 1.
Proof.
  intros k s Hk Hs. destruct (pi_pol k Hk s Hs) as [Hp H1]. split.
  - apply Hp, d_det; auto.
  - rewrite <- H1. apply bsum_ge_elem; auto.
Qed.

Lemma err_range : forall k s, (k < T)%nat -> (s <= N)%nat -> 0 <= err k s <= 1.
Proof. intros k s Hk Hs. unfold err. pose proof (pi_expert_range k s Hk Hs). lra. Qed.

Lemma dist_pi_nonneg : forall k s, (k <= T)%nat -> (s <= N)%nat -> 0 <= dist pi k s.
Proof. intros. eapply dist_nonneg; eauto. Qed.

Lemma dist_expert_nonneg : forall k s, (k <= T)%nat -> (s <= N)%nat -> 0 <= dist (det d) k s.
Proof. intros. eapply dist_nonneg; eauto. apply det_mpolicy; auto. Qed.

(** The "on-track" mass: [ontrack k s] = Pr_pi(a_i = pi*_i(s_i) for all i <= k, s_(k+1) = s). *)
Fixpoint ontrack (k : nat) : vec :=
  match k with
  | O => rho
  | S k' => fun s' => bsum N (fun s => ontrack k' s * (pi k' s (d k' s) * P s (d k' s) s'))
  end.

Lemma ontrack_nonneg : forall k s, (k <= T)%nat -> (s <= N)%nat -> 0 <= ontrack k s.
Proof.
  induction k; intros s Hk Hs; simpl; auto.
  apply bsum_nonneg. intros s0 Hs0. apply Rmult_le_pos; [apply IHk; lia|].
  apply Rmult_le_pos; [apply pi_expert_range; lia | apply P_nonneg; auto; apply d_det; lia].
Qed.

(** Prefix domination (step 1 of the prose proof): on-track mass <= the expert's distribution. *)
Lemma ontrack_le_expert : forall k s, (k <= T)%nat -> (s <= N)%nat -> ontrack k s <= dist (det d) k s.
Proof.
  induction k; intros s Hk Hs; [simpl; lra|].
  rewrite (dist_det N A P T rho d k s d_det ltac:(lia)). simpl ontrack.
  apply bsum_le. intros s0 Hs0.
  pose proof (IHk s0 ltac:(lia) Hs0). pose proof (ontrack_nonneg k s0 ltac:(lia) Hs0).
  pose proof (pi_expert_range k s0 ltac:(lia) Hs0).
  assert (0 <= P s0 (d k s0) s) by (apply P_nonneg; auto; apply d_det; lia).
  apply Rle_trans with (ontrack k s0 * P s0 (d k s0) s).
  - apply Rmult_le_compat_l; [lra|]. rewrite <- (Rmult_1_l (P s0 (d k s0) s)) at 2.
    apply Rmult_le_compat_r; lra.
  - apply Rmult_le_compat_r; lra.
Qed.

Lemma ontrack_le_dist : forall k s, (k <= T)%nat -> (s <= N)%nat -> ontrack k s <= dist pi k s.
Proof.
  induction k; intros s Hk Hs; [simpl; lra|].
  simpl. apply bsum_le. intros s0 Hs0.
  pose proof (IHk s0 ltac:(lia) Hs0). pose proof (ontrack_nonneg k s0 ltac:(lia) Hs0).
  destruct (pi_pol k ltac:(lia) s0 Hs0) as [Hp _].
  assert (H3 : pi k s0 (d k s0) * P s0 (d k s0) s <= bsum (A s0) (fun a => pi k s0 a * P s0 a s)).
  { apply (bsum_ge_elem (A s0) (fun a => pi k s0 a * P s0 a s)).
    - intros a Ha. apply Rmult_le_pos; auto.
    - apply d_det; lia. }
  assert (0 <= pi k s0 (d k s0) * P s0 (d k s0) s).
  { apply Rmult_le_pos; [apply pi_expert_range; lia | apply P_nonneg; auto; apply d_det; lia]. }
  apply Rle_trans with (ontrack k s0 * bsum (A s0) (fun a => pi k s0 a * P s0 a s)).
  - apply Rmult_le_compat_l; lra.
  - apply Rmult_le_compat_r; lra.
Qed.

(** The on-track mass loses exactly the expected disagreement of each step. *)
Lemma ontrack_mass : forall k, (k <= T)%nat ->
  bsum N (ontrack k) = 1 - ssum k (fun i => bsum N (fun s => ontrack i s * err i s)).
Proof.
  induction k; intros Hk; [simpl; lra|].
  simpl ontrack. rewrite bsum_swap.
  rewrite (bsum_ext N _ (fun s => ontrack k s - ontrack k s * err k s)).
  - rewrite bsum_minus, IHk by lia. simpl ssum. ring.
  - intros s Hs.
    rewrite (bsum_ext N _ (fun s' => (ontrack k s * pi k s (d k s)) * P s (d k s) s')) by (intros; ring).
    rewrite bsum_scal_l, P_row_sum by (auto; apply d_det; lia). unfold err. ring.
Qed.

(** Off-track mass: [sum_s (d^(k+1)_pi - ontrack_k)(s) = sum_(i<k) sum_s ontrack_i err_i <= sum_(i<k) eps_i]
    (step 2 of the prose proof). *)
Lemma offtrack_mass : forall k, (k <= T)%nat ->
  bsum N (fun s => dist pi k s - ontrack k s) = ssum k (fun i => bsum N (fun s => ontrack i s * err i s)).
Proof.
  intros k Hk. rewrite bsum_minus, ontrack_mass by auto.
  rewrite (dist_mass N A P T rho P_row_sum rho_sum pi pi_pol k Hk). ring.
Qed.

Lemma ontrack_err_le : forall i, (i < T)%nat ->
  bsum N (fun s => ontrack i s * err i s) <= eps_expert i.
Proof.
  intros i Hi. apply bsum_le. intros s Hs. pose proof (err_range i s Hi Hs).
  apply Rmult_le_compat_r; [lra | apply ontrack_le_expert; lia].
Qed.

(** A state's expected cost under the learner is at most the expert's action cost plus the
    disagreement, and at most 1. *)
Hypothesis C_range : forall s a, (s <= N)%nat -> (a <= A s)%nat -> 0 <= C s a <= 1.

Lemma state_cost_bound : forall k s, (k < T)%nat -> (s <= N)%nat ->
  0 <= bsum (A s) (fun a => pi k s a * C s a) /\
  bsum (A s) (fun a => pi k s a * C s a) <= C s (d k s) + err k s /\
  bsum (A s) (fun a => pi k s a * C s a) <= 1.
Proof.
  intros k s Hk Hs. destruct (pi_pol k Hk s Hs) as [Hp H1].
  assert (Hd : (d k s <= A s)%nat) by (apply d_det; auto).
  split; [| split].
  - apply bsum_nonneg. intros a Ha. apply Rmult_le_pos; [auto | apply C_range; auto].
  - rewrite (bsum_split_at (A s) (d k s) (pi k s) (C s)) by auto.
    assert (bsum (A s) (fun a => (1 - ind (d k s) a) * (pi k s a * C s a))
            <= bsum (A s) (fun a => (1 - ind (d k s) a) * pi k s a)).
    { apply bsum_le. intros a Ha. pose proof (ind_range (d k s) a). pose proof (Hp a Ha).
      pose proof (C_range s a Hs Ha).
      rewrite <- (Rmult_1_r ((1 - ind (d k s) a) * pi k s a)).
      rewrite <- Rmult_assoc. apply Rmult_le_compat_l; [apply Rmult_le_pos|]; lra. }
    rewrite (bsum_off_action (A s) (d k s) (pi k s) Hd H1) in H.
    pose proof (pi_expert_range k s Hk Hs). pose proof (C_range s (d k s) Hs Hd).
    unfold err.
    assert (pi k s (d k s) * C s (d k s) <= C s (d k s)) by nra. lra.
  - rewrite <- H1. apply bsum_le. intros a Ha. pose proof (Hp a Ha). pose proof (C_range s a Hs Ha).
    nra.
Qed.

(** Step 3 of the prose proof: the learner's expected cost at step k+1 exceeds the expert's by
    at most the accumulated disagreement [eps_1 + ... + eps_(k+1)]. *)
Lemma stepcost_bound : forall k, (k < T)%nat ->
  stepcost pi k <= stepcost (det d) k + ssum (S k) eps_expert.
Proof.
  intros k Hk.
  set (m := fun s => bsum (A s) (fun a => pi k s a * C s a)).
  replace (stepcost pi k) with (bsum N (fun s => ontrack k s * m s + (dist pi k s - ontrack k s) * m s))
    by (unfold FiniteHorizon.stepcost; apply bsum_ext; intros; unfold m; ring).
  rewrite bsum_plus.
  assert (H1 : bsum N (fun s => ontrack k s * m s) <= stepcost (det d) k + eps_expert k).
  { rewrite (stepcost_det N A P C T rho d k d_det Hk). unfold eps_expert.
    apply Rle_trans with (bsum N (fun s => ontrack k s * C s (d k s) + ontrack k s * err k s)).
    - apply bsum_le. intros s Hs.
      pose proof (ontrack_nonneg k s ltac:(lia) Hs). destruct (state_cost_bound k s Hk Hs) as [_ [H2 _]].
      unfold m. rewrite <- Rmult_plus_distr_l. apply Rmult_le_compat_l; lra.
    - rewrite bsum_plus. apply Rplus_le_compat.
      + apply bsum_le. intros s Hs. pose proof (C_range s (d k s) Hs (d_det k s Hk Hs)).
        apply Rmult_le_compat_r; [lra | apply ontrack_le_expert; lia].
      + apply bsum_le. intros s Hs. pose proof (err_range k s Hk Hs).
        apply Rmult_le_compat_r; [lra | apply ontrack_le_expert; lia]. }
  assert (H2 : bsum N (fun s => (dist pi k s - ontrack k s) * m s) <= ssum k eps_expert).
  { apply Rle_trans with (bsum N (fun s => dist pi k s - ontrack k s)).
    - apply bsum_le. intros s Hs. pose proof (ontrack_le_dist k s ltac:(lia) Hs).
      destruct (state_cost_bound k s Hk Hs) as [_ [_ H3]]. fold (m s) in H3.
      rewrite <- (Rmult_1_r (dist pi k s - ontrack k s)) at 2. apply Rmult_le_compat_l; lra.
    - rewrite offtrack_mass by lia. apply ssum_le. intros i Hi. apply ontrack_err_le. lia. }
  simpl ssum. lra.
Qed.

(** ** Behaviour cloning, refined form (proofs/behaviour_cloning.md):
    [J(pi) <= J(pi^* ) + sum_(t=1..T) (T - t + 1) eps_t]; with the crate's index k = t - 1 the
    weight is [T - k] ([refined_bound] in src/imitate/behaviour_cloning.rs). *)
Theorem bc_refined_bound :
  J pi <= J (det d) + ssum T (fun k => INR (T - k) * eps_expert k).
Proof.
  unfold J, FiniteHorizon.J. rewrite <- ssum_triangle, <- ssum_plus.
  apply ssum_le. intros k Hk. apply stepcost_bound; auto.
Qed.

(** ** Behaviour cloning, Ross & Bagnell Theorem 2.1: [J(pi) <= J(pi^* ) + T^2 eps] with
    [eps = (1/T) sum_t eps_t] ([bound = expert_cost + T*T*epsilon] in the crate). *)
Theorem bc_quadratic_bound : (0 < T)%nat ->
  J pi <= J (det d) + INR T * INR T * (ssum T eps_expert / INR T).
Proof.
  intros HT. eapply Rle_trans; [apply bc_refined_bound|]. apply Rplus_le_compat_l.
  assert (0 < INR T) by (apply lt_0_INR; auto).
  replace (INR T * INR T * (ssum T eps_expert / INR T)) with (ssum T (fun k => INR T * eps_expert k))
    by (rewrite ssum_scal_l; field; lra).
  apply ssum_le. intros k Hk. apply Rmult_le_compat_r.
  - apply bsum_nonneg. intros s Hs. apply Rmult_le_pos; [apply dist_expert_nonneg; lia | apply err_range; auto].
  - apply le_INR. lia.
Qed.
End Imitation.

(** ** Forward Training (proofs/forward_training.md; Ross & Bagnell 2010 Thm 3.1):
    [J(pi) <= J(pi^* ) + u T eps], eps measured on the learner's own distribution, and
    [u] any upper bound on the expert's advantage [A^E_t(s,a)] over steps, actions and the
    states the learner reaches ([d^t_pi(s) > 0]).  No bound on the costs is needed. *)
Section Forward.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable C : nat -> nat -> R.
Variable T : nat.
Variable rho : vec.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Variable d : nat -> nat -> nat.
Hypothesis d_det : mdet N A T d.
Variable pi : nat -> nat -> nat -> R.
Hypothesis pi_pol : mpolicy N A T pi.

Local Notation dist := (dist N A P rho).
Local Notation J := (J N A P C T rho).
Local Notation AE := (AE N A P C T).

Theorem forward_training_bound : forall u,
  (forall k s a, (k < T)%nat -> (s <= N)%nat -> (a <= A s)%nat -> 0 < dist pi k s -> AE (det d) k s a <= u) ->
  J pi <= J (det d) + u * ssum T (eps_own N A P rho d pi).
Proof.
  intros u Hu.
  pose proof (performance_difference_finite N A P C T rho pi (det d) pi_pol (det_mpolicy N A T d d_det)).
  assert (Hle : ssum T (fun k => bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * AE (det d) k s a)))
                <= u * ssum T (eps_own N A P rho d pi)).
  { rewrite <- ssum_scal_l. apply ssum_le. intros k Hk. unfold eps_own. rewrite <- bsum_scal_l.
    apply bsum_le. intros s Hs. destruct (pi_pol k Hk s Hs) as [Hp H1].
    assert (Hd : (d k s <= A s)%nat) by (apply d_det; auto).
    pose proof (dist_nonneg N A P T rho P_nonneg rho_nonneg pi pi_pol k ltac:(lia) s Hs) as Hdn.
    destruct (Rle_lt_or_eq_dec 0 (dist pi k s) Hdn) as [Hpos | Hzero].
    - rewrite (bsum_split_at (A s) (d k s) (pi k s) (AE (det d) k s)) by auto.
      rewrite (AE_det_zero N A P C T d k s d_det Hk Hs), Rmult_0_r, Rplus_0_l.
      assert (bsum (A s) (fun a => (1 - ind (d k s) a) * (pi k s a * AE (det d) k s a))
              <= bsum (A s) (fun a => u * ((1 - ind (d k s) a) * pi k s a))).
      { apply bsum_le. intros a Ha. pose proof (ind_range (d k s) a). pose proof (Hp a Ha).
        pose proof (Hu k s a Hk Hs Ha Hpos).
        assert (0 <= (1 - ind (d k s) a) * pi k s a) by (apply Rmult_le_pos; lra).
        replace ((1 - ind (d k s) a) * (pi k s a * AE (det d) k s a))
          with (((1 - ind (d k s) a) * pi k s a) * AE (det d) k s a) by ring.
        rewrite (Rmult_comm u). apply Rmult_le_compat_l; auto. }
      rewrite bsum_scal_l, (bsum_off_action (A s) (d k s) (pi k s) Hd H1) in H0.
      unfold err. replace (u * (dist pi k s * (1 - pi k s (d k s))))
        with (dist pi k s * (u * (1 - pi k s (d k s)))) by ring.
      apply Rmult_le_compat_l; lra.
    - rewrite <- Hzero. lra. }
  lra.
Qed.

(** The crate's form [bound = expert_cost + u * T * epsilon], [epsilon = (1/T) sum_t eps_t]. *)
Corollary forward_training_uTeps : forall u, (0 < T)%nat ->
  (forall k s a, (k < T)%nat -> (s <= N)%nat -> (a <= A s)%nat -> 0 < dist pi k s -> AE (det d) k s a <= u) ->
  J pi <= J (det d) + u * INR T * (ssum T (eps_own N A P rho d pi) / INR T).
Proof.
  intros u HT Hu. assert (0 < INR T) by (apply lt_0_INR; auto).
  replace (u * INR T * (ssum T (eps_own N A P rho d pi) / INR T)) with (u * ssum T (eps_own N A P rho d pi))
    by (field; lra).
  apply forward_training_bound; auto.
Qed.
End Forward.
