(** * FiniteHorizon: finite-horizon costs, state distributions, the reference policy's
    cost-to-go and the finite-horizon performance difference lemma
    (proofs/performance_difference.md, cost form; docs/theory.md §0)

    Conventions of the crate's imitation module: steps t = 1..T, costs [C s a] minimised,
    J(pi) = E_pi [sum_(t=1..T) C(s_t, a_t)], s_1 ~ rho.  In Coq a step is indexed by
    [k = t - 1 = 0..T-1] (the crate's array index).  A Markov policy [pi k s a] may be
    non-stationary and stochastic.  Costs are any reals here (the bounds of Imitation.v add
    0 <= C <= 1). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

(** [ssum n f] = f 0 + ... + f (n-1) (empty when n = 0). *)
Fixpoint ssum (n : nat) (f : nat -> R) : R :=
  match n with O => 0 | S n' => ssum n' f + f n' end.

Lemma ssum_ext : forall n f g, (forall i, (i < n)%nat -> f i = g i) -> ssum n f = ssum n g.
Proof.
  induction n; intros f g H; simpl; [reflexivity|].
  rewrite (IHn f g) by (intros; apply H; lia). rewrite (H n) by lia. reflexivity.
Qed.

Lemma ssum_le : forall n f g, (forall i, (i < n)%nat -> f i <= g i) -> ssum n f <= ssum n g.
Proof.
  induction n; intros f g H; simpl; [lra|].
  apply Rplus_le_compat; [apply IHn; intros; apply H; lia | apply H; lia].
Qed.

Lemma ssum_plus : forall n f g, ssum n (fun i => f i + g i) = ssum n f + ssum n g.
Proof. induction n; intros; simpl; [ring | rewrite IHn; ring]. Qed.

Lemma ssum_scal_l : forall n c f, ssum n (fun i => c * f i) = c * ssum n f.
Proof. induction n; intros; simpl; [ring | rewrite IHn; ring]. Qed.

Lemma ssum_nonneg : forall n f, (forall i, (i < n)%nat -> 0 <= f i) -> 0 <= ssum n f.
Proof.
  intros n f H. apply Rle_trans with (ssum n (fun _ => 0)).
  - clear H. induction n; simpl; lra.
  - apply ssum_le. auto.
Qed.

Lemma ssum_const : forall n x, ssum n (fun _ => x) = INR n * x.
Proof.
  induction n; intros x; [simpl; ring|].
  change (ssum (S n) (fun _ => x)) with (ssum n (fun _ => x) + x). rewrite IHn, S_INR. ring.
Qed.

(** Telescoping: [sum_(k<n) (a_k + X_(k+1) - X_k) = sum_(k<n) a_k + X_n - X_0]. *)
Lemma ssum_telescope : forall n a X,
  ssum n (fun k => a k + X (S k) - X k) = ssum n a + X n - X O.
Proof. induction n; intros; simpl; [ring | rewrite IHn; ring]. Qed.

(** [sum_(k<n) sum_(i<=k) f i = sum_(i<n) (n - i) f i]. *)
Lemma ssum_triangle : forall n f,
  ssum n (fun k => ssum (S k) f) = ssum n (fun i => INR (n - i) * f i).
Proof.
  induction n; intros f; [reflexivity|].
  change (ssum (S n) (fun k => ssum (S k) f)) with (ssum n (fun k => ssum (S k) f) + ssum (S n) f).
  rewrite IHn. change (ssum (S n) f) with (ssum n f + f n).
  change (ssum (S n) (fun i => INR (S n - i) * f i)) with
         (ssum n (fun i => INR (S n - i) * f i) + INR (S n - n) * f n).
  replace (S n - n)%nat with 1%nat by lia.
  rewrite (ssum_ext n (fun i => INR (S n - i) * f i) (fun i => INR (n - i) * f i + f i)).
  - rewrite ssum_plus. simpl INR. ring.
  - intros i Hi. replace (S n - i)%nat with (S (n - i)) by lia. rewrite S_INR. ring.
Qed.

(** An element of a non-negative sum is at most the sum. *)
Lemma bsum_ge_elem : forall k f i, (forall j, (j <= k)%nat -> 0 <= f j) -> (i <= k)%nat -> f i <= bsum k f.
Proof.
  induction k; intros f i H Hi; simpl.
  - replace i with O by lia. lra.
  - destruct (Nat.eq_dec i (S k)) as [->|Hne].
    + pose proof (bsum_nonneg k f (fun j Hj => H j ltac:(lia))). lra.
    + pose proof (IHk f i (fun j Hj => H j ltac:(lia)) ltac:(lia)). pose proof (H (S k) (le_n _)). lra.
Qed.

(** The indicator of action [i]: [ind i a = 1] if [a = i], else 0. *)
Definition ind (i a : nat) : R := if Nat.eqb a i then 1 else 0.

Lemma bsum_ind : forall k i f, (i <= k)%nat -> bsum k (fun a => ind i a * f a) = f i.
Proof.
  induction k; intros i f Hi; simpl.
  - replace i with O by lia. unfold ind. simpl. ring.
  - unfold ind at 2. destruct (Nat.eqb_spec (S k) i) as [<-|Hne].
    + rewrite (bsum_ext k _ (fun _ => 0)).
      * rewrite bsum_zero. ring.
      * intros a Ha. unfold ind. destruct (Nat.eqb_spec a (S k)); [lia | ring].
    + rewrite IHk by lia. ring.
Qed.

Lemma bsum_ind_only : forall k i, (i <= k)%nat -> bsum k (ind i) = 1.
Proof.
  intros k i Hi. rewrite (bsum_ext k _ (fun a => ind i a * 1)) by (intros; ring). apply bsum_ind; auto.
Qed.

Lemma ind_range : forall i a, 0 <= ind i a <= 1.
Proof. intros. unfold ind. destruct (Nat.eqb a i); lra. Qed.

Section Finite.
Variable N : nat.                      (** states 0..N *)
Variable A : nat -> nat.               (** actions of s: 0..A s *)
Variable P : nat -> nat -> nat -> R.   (** P s a s' *)
Variable C : nat -> nat -> R.          (** cost C s a *)
Variable T : nat.                      (** horizon *)
Variable rho : vec.                    (** start distribution *)
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.

(** A Markov policy: a stochastic policy at every step [k < T]. *)
Definition mpolicy (pi : nat -> nat -> nat -> R) := forall k, (k < T)%nat -> policy N A (pi k).

(** [dist pi k] = d^(k+1)_pi, the distribution of the state at step t = k+1. *)
Fixpoint dist (pi : nat -> nat -> nat -> R) (k : nat) : vec :=
  match k with
  | O => rho
  | S k' => fun s' => bsum N (fun s => dist pi k' s * bsum (A s) (fun a => pi k' s a * P s a s'))
  end.

(** Expected cost at step k+1 and the total expected cost J(pi). *)
Definition stepcost (pi : nat -> nat -> nat -> R) (k : nat) : R :=
  bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * C s a)).
Definition J (pi : nat -> nat -> nat -> R) : R := ssum T (stepcost pi).

(** Cost-to-go of a reference policy [E] (stochastic, non-stationary allowed):
    [VE E k] = V^E_(k+1) with V^E_(T+1) = 0, built by backward recursion on the number
    [m] of remaining steps. *)
Fixpoint Wrem (E : nat -> nat -> nat -> R) (m : nat) : vec :=
  match m with
  | O => fun _ => 0
  | S m' => fun s => bsum (A s) (fun a => E (T - S m')%nat s a *
                                        (C s a + bsum N (fun s' => P s a s' * Wrem E m' s')))
  end.
Definition VE (E : nat -> nat -> nat -> R) (k : nat) : vec := Wrem E (T - k).
Definition QE (E : nat -> nat -> nat -> R) (k s a : nat) : R :=
  C s a + bsum N (fun s' => P s a s' * VE E (S k) s').
Definition AE (E : nat -> nat -> nat -> R) (k s a : nat) : R := QE E k s a - VE E k s.

Lemma VE_end : forall E s, VE E T s = 0.
Proof. intros. unfold VE. rewrite Nat.sub_diag. reflexivity. Qed.

Lemma VE_step : forall E k s, (k < T)%nat -> VE E k s = bsum (A s) (fun a => E k s a * QE E k s a).
Proof.
  intros E k s Hk. unfold VE, QE. replace (T - k)%nat with (S (T - S k)) by lia. simpl Wrem.
  replace (T - S (T - S k))%nat with k by lia. reflexivity.
Qed.

(** Distributions stay distributions. *)
Lemma dist_nonneg : forall pi, mpolicy pi -> forall k, (k <= T)%nat -> forall s, (s <= N)%nat -> 0 <= dist pi k s.
Proof.
  intros pi Hpi k. induction k; intros Hk s Hs; simpl; auto.
  apply bsum_nonneg. intros s0 Hs0. apply Rmult_le_pos; [apply IHk; lia|].
  apply bsum_nonneg. intros a Ha. destruct (Hpi k ltac:(lia) s0 Hs0) as [Hp _].
  apply Rmult_le_pos; auto.
Qed.

(** [sum_s' (sum_s x_s sum_a w_sa P(s'|s,a)) V_s' = sum_s x_s sum_a w_sa sum_s' P(s'|s,a) V_s']. *)
Lemma push_forward : forall (x : vec) (w : nat -> nat -> R) (V : vec),
  bsum N (fun s' => bsum N (fun s => x s * bsum (A s) (fun a => w s a * P s a s')) * V s') =
  bsum N (fun s => x s * bsum (A s) (fun a => w s a * bsum N (fun s' => P s a s' * V s'))).
Proof.
  intros x w V.
  rewrite (bsum_ext N _ (fun s' => bsum N (fun s => bsum (A s) (fun a => x s * w s a * P s a s' * V s'))))
    by (intros; rewrite <- bsum_scal_r; apply bsum_ext; intros; rewrite <- bsum_scal_l, <- bsum_scal_r;
        apply bsum_ext; intros; ring).
  rewrite bsum_swap. apply bsum_ext. intros s Hs.
  rewrite bsum_swap, <- (bsum_scal_l (A s) (x s)). apply bsum_ext. intros a Ha.
  rewrite <- (bsum_scal_l N (w s a)), <- (bsum_scal_l N (x s)). apply bsum_ext. intros; ring.
Qed.

Lemma dist_mass : forall pi, mpolicy pi -> forall k, (k <= T)%nat -> bsum N (dist pi k) = 1.
Proof.
  intros pi Hpi k. induction k; intros Hk; simpl; auto.
  rewrite (bsum_ext N _ (fun s' => bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * P s a s')) * 1))
    by (intros; ring).
  rewrite push_forward.
  rewrite (bsum_ext N _ (fun s => dist pi k s * 1)).
  - rewrite (bsum_ext N _ (dist pi k)) by (intros; ring). apply IHk; lia.
  - intros s Hs. destruct (Hpi k ltac:(lia) s Hs) as [_ H1]. f_equal.
    rewrite (bsum_ext (A s) _ (pi k s)); [exact H1|]. intros a Ha.
    rewrite (bsum_ext N _ (P s a)) by (intros; ring). rewrite P_row_sum by auto. ring.
Qed.

(** One step of the telescoping sum. *)
Lemma pdl_step : forall pi E, mpolicy pi -> forall k, (k < T)%nat ->
  bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * AE E k s a)) =
  stepcost pi k + bsum N (fun s => dist pi (S k) s * VE E (S k) s) - bsum N (fun s => dist pi k s * VE E k s).
Proof.
  intros pi E Hpi k Hk. unfold stepcost.
  change (bsum N (fun s => dist pi (S k) s * VE E (S k) s)) with
    (bsum N (fun s' => bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * P s a s')) * VE E (S k) s')).
  rewrite push_forward. rewrite <- bsum_plus, <- bsum_minus. apply bsum_ext. intros s Hs.
  destruct (Hpi k Hk s Hs) as [_ H1].
  unfold AE, QE.
  rewrite (bsum_ext (A s) (fun a => pi k s a * (C s a + bsum N (fun s' => P s a s' * VE E (S k) s') - VE E k s))
             (fun a => (pi k s a * C s a + pi k s a * bsum N (fun s' => P s a s' * VE E (S k) s')) - pi k s a * VE E k s))
    by (intros; ring).
  rewrite bsum_minus, bsum_plus, bsum_scal_r, H1. ring.
Qed.

(** J(pi) - E_rho V^E_1 = sum_t E_(d^t_pi) sum_a pi_t(a|s) A^E_t(s,a), for every Markov pi. *)
Theorem pdl_identity : forall pi E, mpolicy pi ->
  ssum T (fun k => bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * AE E k s a))) =
  J pi - bsum N (fun s => rho s * VE E O s).
Proof.
  intros pi E Hpi.
  set (X := fun k => bsum N (fun s => dist pi k s * VE E k s)).
  rewrite (ssum_ext T _ (fun k => stepcost pi k + X (S k) - X k))
    by (intros; unfold X; apply pdl_step; auto).
  rewrite ssum_telescope. unfold J, X. simpl dist.
  rewrite (bsum_ext N (fun s => dist pi T s * VE E T s) (fun _ => 0)) by (intros; rewrite VE_end; ring).
  rewrite bsum_zero. ring.
Qed.

(** The reference policy's own expected cost is E_rho V^E_1. *)
Theorem J_reference : forall E, mpolicy E -> J E = bsum N (fun s => rho s * VE E O s).
Proof.
  intros E HE. pose proof (pdl_identity E E HE).
  rewrite (ssum_ext T _ (fun _ => 0)) in H.
  - assert (ssum T (fun _ => 0) = 0) by (clear; induction T; simpl; lra). lra.
  - intros k Hk. rewrite (bsum_ext N _ (fun _ => 0)); [apply bsum_zero|].
    intros s Hs. unfold AE. destruct (HE k Hk s Hs) as [_ H1].
    rewrite (bsum_ext (A s) _ (fun a => E k s a * QE E k s a - E k s a * VE E k s)) by (intros; ring).
    rewrite bsum_minus, bsum_scal_r, H1, <- VE_step by auto. ring.
Qed.

(** ** Performance difference lemma, finite horizon, cost form:
    J(pi) - J(E) = sum_(t=1..T) E_(s ~ d^t_pi) E_(a ~ pi_t(.|s)) A^E_t(s,a),
    for every Markov policy pi and every Markov reference policy E (neither needs to be optimal). *)
Theorem performance_difference_finite : forall pi E, mpolicy pi -> mpolicy E ->
  J pi - J E = ssum T (fun k => bsum N (fun s => dist pi k s * bsum (A s) (fun a => pi k s a * AE E k s a))).
Proof. intros pi E Hpi HE. rewrite pdl_identity, (J_reference E HE) by auto. ring. Qed.

(** A deterministic Markov policy [d k s] as a stochastic one (the indicator of its action). *)
Definition det (d : nat -> nat -> nat) : nat -> nat -> nat -> R := fun k s a => ind (d k s) a.
Definition mdet (d : nat -> nat -> nat) := forall k s, (k < T)%nat -> (s <= N)%nat -> (d k s <= A s)%nat.

Lemma det_mpolicy : forall d, mdet d -> mpolicy (det d).
Proof.
  intros d Hd k Hk s Hs. split.
  - intros a Ha. apply ind_range.
  - apply bsum_ind_only. auto.
Qed.

(** For a deterministic reference, its own action has zero advantage. *)
Lemma AE_det_zero : forall d k s, mdet d -> (k < T)%nat -> (s <= N)%nat -> AE (det d) k s (d k s) = 0.
Proof.
  intros d k s Hd Hk Hs. unfold AE. rewrite VE_step by auto. unfold det. rewrite bsum_ind by auto. ring.
Qed.

(** Its state distribution follows the chosen actions. *)
Lemma dist_det : forall d k s', mdet d -> (k < T)%nat ->
  dist (det d) (S k) s' = bsum N (fun s => dist (det d) k s * P s (d k s) s').
Proof.
  intros d k s' Hd Hk. simpl. apply bsum_ext. intros s Hs. f_equal. unfold det.
  apply (bsum_ind (A s) (d k s) (fun a => P s a s')). auto.
Qed.

Lemma stepcost_det : forall d k, mdet d -> (k < T)%nat ->
  stepcost (det d) k = bsum N (fun s => dist (det d) k s * C s (d k s)).
Proof.
  intros d k Hd Hk. unfold stepcost. apply bsum_ext. intros s Hs. f_equal. unfold det.
  apply (bsum_ind (A s) (d k s) (fun a => C s a)). auto.
Qed.
End Finite.
