(** * ExactCertificate: the optimality check of the exact-rational certificate
    (proofs/exact_certificate.md; src/plan/exact.rs)

    For a deterministic policy [d] with value [V^d]: [d] is optimal ([V^d = V*]) iff
    [V^d(s) >= r(s,a) + g sum_s' P(s'|s,a) V^d(s')] for every pair (s,a); and if [d] is not
    optimal, some pair has a strictly positive margin [Q^d(s,a) - V^d(s) > 0].
    (Stated over the reals with rows summing to 1; the computation over Q is a special case.) *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section Exact.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation T := (T N A P r g).
Local Notation Q := (Q N P r g).
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.
Variable d : nat -> nat.
Hypothesis d_det : det_policy N A d.
Variable Vd : vec.
Hypothesis Vd_fixed : fixed_point N (Td N P r g d) Vd.

(** The check of the certificate: every pair (s,a) has [Q^d(s,a) <= V^d(s)]. *)
Definition certificate_holds : Prop :=
  forall s a, (s <= N)%nat -> (a <= A s)%nat -> Q Vd s a <= Vd s.

Theorem exact_certificate_iff : certificate_holds <-> veq N Vd Vstar.
Proof.
  split.
  - intros H. apply (T_fixed_point_unique N A P r g g_range P_nonneg P_row_sum); auto.
    intros s Hs. apply Rle_antisym.
    + unfold Bellman.T. apply bmax_le. intros a Ha. apply H; auto.
    + rewrite <- (Vd_fixed s Hs) at 1. unfold Bellman.Td, Bellman.T. apply bmax_ge; auto.
  - intros H s a Hs Ha.
    assert (E : veq N (T Vd) Vd).
    { intros i Hi. rewrite (H i Hi). rewrite <- (Vstar_fixed i Hi).
      apply Rle_antisym; apply (T_monotone N A P r g g_range P_nonneg); auto;
        intros j Hj; rewrite H by auto; lra. }
    rewrite <- (E s Hs). unfold Bellman.T. apply (bmax_ge (A s) (Q Vd s) a Ha).
Qed.

(** Bounded search: a decidable property either holds on [0..k] or fails somewhere there. *)
Lemma bounded_search : forall (p : nat -> Prop), (forall i, {p i} + {~ p i}) ->
  forall k, {forall i, (i <= k)%nat -> p i} + {exists i, (i <= k)%nat /\ ~ p i}.
Proof.
  intros p Hdec k. induction k as [|k IH].
  - destruct (Hdec 0%nat) as [H|H].
    + left. intros i Hi. replace i with 0%nat by lia. exact H.
    + right. exists 0%nat. split; [lia | exact H].
  - destruct IH as [IH|IH].
    + destruct (Hdec (S k)) as [H|H].
      * left. intros i Hi. destruct (Nat.eq_dec i (S k)) as [->|Hne]; [exact H | apply IH; lia].
      * right. exists (S k). split; [lia | exact H].
    + right. destruct IH as [i [Hi Hn]]. exists i. split; [lia | exact Hn].
Qed.

(** A non-optimal policy fails the check at some pair with a strictly positive margin
    (found by a finite search; no tolerance). *)
Theorem exact_certificate_witness : ~ veq N Vd Vstar ->
  exists s a, (s <= N)%nat /\ (a <= A s)%nat /\ 0 < Q Vd s a - Vd s.
Proof.
  intros Hn.
  assert (Hdec_s : forall s, {forall a, (a <= A s)%nat -> Q Vd s a <= Vd s} +
                             {~ (forall a, (a <= A s)%nat -> Q Vd s a <= Vd s)}).
  { intros s. destruct (bounded_search (fun a => Q Vd s a <= Vd s) (fun a => Rle_dec _ _) (A s)) as [H|H].
    - left. exact H.
    - right. intros Hall. destruct H as [a [Ha Hna]]. apply Hna, Hall, Ha. }
  destruct (bounded_search _ Hdec_s N) as [H|H].
  - exfalso. apply Hn. apply exact_certificate_iff. intros s a Hs Ha. apply H; auto.
  - destruct H as [s [Hs Hns]].
    destruct (bounded_search (fun a => Q Vd s a <= Vd s) (fun a => Rle_dec _ _) (A s)) as [Ha|[a [Ha Hna]]].
    + exfalso. apply Hns. exact Ha.
    + exists s, a. split; [exact Hs | split; [exact Ha|]]. apply Rnot_le_lt in Hna. lra.
Qed.
End Exact.
