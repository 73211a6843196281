(** * Prelim: finite sums and maxima over an index range [0..k]

    Everything in this development is indexed by natural numbers: the states of an MDP are
    [0..N] (so |S| = N+1 >= 1), the actions of state [s] are [0..A s].  A range [0..k] is never
    empty, so maxima and minima always exist and are attained.  We use our own recursive
    definitions rather than a library so that every lemma used is proved here. *)

From Coq Require Import Reals Lra Lia.
Open Scope R_scope.

(** [bsum k f] = f 0 + f 1 + ... + f k. *)
Fixpoint bsum (k : nat) (f : nat -> R) : R :=
  match k with O => f O | S k' => bsum k' f + f (S k') end.

(** [bmax k f] = max { f i | i <= k }. *)
Fixpoint bmax (k : nat) (f : nat -> R) : R :=
  match k with O => f O | S k' => Rmax (bmax k' f) (f (S k')) end.

(** [bmin k f] = min { f i | i <= k }. *)
Definition bmin (k : nat) (f : nat -> R) : R := - bmax k (fun i => - f i).

(** [bargmax k f]: the lowest index [i <= k] with [f i = bmax k f] (a tie keeps the earlier index,
    as the crate's "ties -> lowest action" rule). *)
Fixpoint bargmax (k : nat) (f : nat -> R) : nat :=
  match k with
  | O => O
  | S k' => if Rle_dec (f (S k')) (bmax k' f) then bargmax k' f else S k'
  end.

(** ** Maxima *)

Lemma bmax_ge : forall k f i, (i <= k)%nat -> f i <= bmax k f.
Proof.
  induction k; intros f i Hi; simpl.
  - replace i with O by lia. lra.
  - destruct (Nat.eq_dec i (S k)) as [->|Hne].
    + apply Rmax_r.
    + eapply Rle_trans; [apply IHk; lia | apply Rmax_l].
Qed.

Lemma bmax_le : forall k f M, (forall i, (i <= k)%nat -> f i <= M) -> bmax k f <= M.
Proof.
  induction k; intros f M H; simpl.
  - apply H; lia.
  - apply Rmax_lub; [apply IHk; intros; apply H; lia | apply H; lia].
Qed.

Lemma bargmax_spec : forall k f, (bargmax k f <= k)%nat /\ f (bargmax k f) = bmax k f.
Proof.
  induction k; intros f; simpl.
  - split; [lia | reflexivity].
  - destruct (IHk f) as [H1 H2].
    destruct (Rle_dec (f (S k)) (bmax k f)) as [Hle|Hnle].
    + split; [lia|]. rewrite Rmax_left; auto.
    + split; [lia|]. rewrite Rmax_right; [reflexivity | lra].
Qed.

Lemma bmax_attained : forall k f, exists i, (i <= k)%nat /\ bmax k f = f i.
Proof.
  intros k f. destruct (bargmax_spec k f) as [H1 H2]. exists (bargmax k f). split; auto.
Qed.

Lemma bmax_mono : forall k f g, (forall i, (i <= k)%nat -> f i <= g i) -> bmax k f <= bmax k g.
Proof.
  intros k f g H. apply bmax_le. intros i Hi.
  eapply Rle_trans; [apply H; auto | apply bmax_ge; auto].
Qed.

Lemma bmax_ext : forall k f g, (forall i, (i <= k)%nat -> f i = g i) -> bmax k f = bmax k g.
Proof.
  intros k f g H. apply Rle_antisym; apply bmax_mono; intros i Hi; rewrite H; auto; lra.
Qed.

Lemma bmax_shift : forall k f c, bmax k (fun i => f i + c) = bmax k f + c.
Proof.
  intros k f c. apply Rle_antisym.
  - apply bmax_le. intros i Hi. pose proof (bmax_ge k f i Hi). lra.
  - destruct (bmax_attained k f) as [i [Hi He]]. rewrite He.
    apply (bmax_ge k (fun i => f i + c) i Hi).
Qed.

Lemma bmax_const : forall k c, bmax k (fun _ => c) = c.
Proof.
  intros k c. apply Rle_antisym; [apply bmax_le; intros; lra | apply (bmax_ge k (fun _ => c) 0); lia].
Qed.

(** ** Minima *)

Lemma bmin_le : forall k f i, (i <= k)%nat -> bmin k f <= f i.
Proof. intros k f i Hi. unfold bmin. pose proof (bmax_ge k (fun i => - f i) i Hi). simpl in H. lra. Qed.

Lemma bmin_ge : forall k f M, (forall i, (i <= k)%nat -> M <= f i) -> M <= bmin k f.
Proof.
  intros k f M H. unfold bmin.
  assert (bmax k (fun i => - f i) <= - M) by (apply bmax_le; intros i Hi; specialize (H i Hi); lra).
  lra.
Qed.

Lemma bmin_attained : forall k f, exists i, (i <= k)%nat /\ bmin k f = f i.
Proof.
  intros k f. unfold bmin. destruct (bmax_attained k (fun i => - f i)) as [i [Hi He]].
  exists i. split; auto. rewrite He. lra.
Qed.

Lemma bmin_le_bmax : forall k f, bmin k f <= bmax k f.
Proof.
  intros k f. eapply Rle_trans; [apply (bmin_le k f 0); lia | apply bmax_ge; lia].
Qed.

(** ** Sums *)

Lemma bsum_ext : forall k f g, (forall i, (i <= k)%nat -> f i = g i) -> bsum k f = bsum k g.
Proof.
  induction k; intros f g H; simpl.
  - apply H; lia.
  - rewrite (IHk f g) by (intros; apply H; lia). rewrite (H (S k)) by lia. reflexivity.
Qed.

Lemma bsum_le : forall k f g, (forall i, (i <= k)%nat -> f i <= g i) -> bsum k f <= bsum k g.
Proof.
  induction k; intros f g H; simpl.
  - apply H; lia.
  - apply Rplus_le_compat; [apply IHk; intros; apply H; lia | apply H; lia].
Qed.

Lemma bsum_plus : forall k f g, bsum k (fun i => f i + g i) = bsum k f + bsum k g.
Proof. induction k; intros f g; simpl; [reflexivity | rewrite IHk; ring]. Qed.

Lemma bsum_minus : forall k f g, bsum k (fun i => f i - g i) = bsum k f - bsum k g.
Proof. induction k; intros f g; simpl; [reflexivity | rewrite IHk; ring]. Qed.

Lemma bsum_scal_l : forall k c f, bsum k (fun i => c * f i) = c * bsum k f.
Proof. induction k; intros c f; simpl; [reflexivity | rewrite IHk; ring]. Qed.

Lemma bsum_scal_r : forall k c f, bsum k (fun i => f i * c) = bsum k f * c.
Proof. induction k; intros c f; simpl; [reflexivity | rewrite IHk; ring]. Qed.

Lemma bsum_zero : forall k, bsum k (fun _ => 0) = 0.
Proof. induction k; simpl; [reflexivity | rewrite IHk; ring]. Qed.

(** Exchange of two finite sums. *)
Lemma bsum_swap : forall n m (f : nat -> nat -> R),
  bsum n (fun i => bsum m (fun j => f i j)) = bsum m (fun j => bsum n (fun i => f i j)).
Proof.
  induction n; intros m f; simpl.
  - reflexivity.
  - rewrite IHn. rewrite <- bsum_plus. reflexivity.
Qed.

(** A convex combination lies between the minimum and the maximum. *)
Lemma convex_le_bmax : forall k (w f : nat -> R),
  (forall i, (i <= k)%nat -> 0 <= w i) -> bsum k w = 1 ->
  bsum k (fun i => w i * f i) <= bmax k f.
Proof.
  intros k w f Hw H1.
  apply Rle_trans with (bsum k (fun i => w i * bmax k f)).
  - apply bsum_le. intros i Hi. apply Rmult_le_compat_l; [auto | apply bmax_ge; auto].
  - rewrite bsum_scal_r, H1. lra.
Qed.

Lemma convex_ge_bmin : forall k (w f : nat -> R),
  (forall i, (i <= k)%nat -> 0 <= w i) -> bsum k w = 1 ->
  bmin k f <= bsum k (fun i => w i * f i).
Proof.
  intros k w f Hw H1.
  apply Rle_trans with (bsum k (fun i => w i * bmin k f)).
  - rewrite bsum_scal_r, H1. lra.
  - apply bsum_le. intros i Hi. apply Rmult_le_compat_l; [auto | apply bmin_le; auto].
Qed.

Lemma bsum_nonneg : forall k f, (forall i, (i <= k)%nat -> 0 <= f i) -> 0 <= bsum k f.
Proof.
  intros k f H. rewrite <- (bsum_zero k). apply bsum_le. auto.
Qed.

Lemma pow_le_one : forall x n, 0 <= x <= 1 -> x ^ n <= 1.
Proof.
  intros x n Hx. induction n; simpl; [lra|].
  assert (0 <= x ^ n) by (apply pow_le; lra). nra.
Qed.

(** [c = g/(1-g) >= 0] for a discount [0 <= g < 1]. *)
Lemma c_nonneg : forall g, 0 <= g < 1 -> 0 <= g / (1 - g).
Proof. intros g H. unfold Rdiv. apply Rmult_le_pos; [lra | apply Rlt_le, Rinv_0_lt_compat; lra]. Qed.
