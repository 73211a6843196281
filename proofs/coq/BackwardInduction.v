(** * BackwardInduction: finite-horizon backward induction is optimal among Markov policies
    (proofs/finite_horizon.md; src/plan/finite_horizon.rs)

    Rewards [r s a] maximised, discount [g] in [0,1] (g = 1 allowed), terminal value [term],
    horizon T.  Values are indexed by the number [m] of remaining steps; the step index of the
    crate is [k = T - m] (0-based), so a Markov policy [sigma k s a] acts at step [k].
      Vbi 0 = term,  Vbi (m+1) s = max_a [ r s a + g sum_s' P(s'|s,a) Vbi m s' ]
    For every Markov policy sigma (stochastic, non-stationary) its value with m steps to go is at
    most Vbi m, and the greedy (lowest-index) deterministic policy attains Vbi. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon.
Open Scope R_scope.

Section BI.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g <= 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Variable T : nat.
Variable term : vec.

Definition Qbi (V : vec) (s a : nat) : R := r s a + g * bsum N (fun s' => P s a s' * V s').

Fixpoint Vbi (m : nat) : vec :=
  match m with O => term | S m' => fun s => bmax (A s) (Qbi (Vbi m') s) end.

(** The value of a Markov policy with [m] steps to go (it acts at step [T - m]). *)
Fixpoint Vpol (sigma : nat -> nat -> nat -> R) (m : nat) : vec :=
  match m with
  | O => term
  | S m' => fun s => bsum (A s) (fun a => sigma (T - S m')%nat s a * Qbi (Vpol sigma m') s a)
  end.

(** The backward-induction policy: at step k (T - k steps to go), the lowest action maximising
    Q with continuation value [Vbi (T - k - 1)]. *)
Definition bi_policy (k s : nat) : nat := bargmax (A s) (Qbi (Vbi (pred (T - k))) s).

Lemma Qbi_ext : forall U V s a, veq N U V -> Qbi U s a = Qbi V s a.
Proof. intros U V s a H. unfold Qbi. f_equal. f_equal. apply bsum_ext. intros. rewrite H; auto. Qed.

Lemma Qbi_mono : forall U V s a, vle N U V -> (s <= N)%nat -> (a <= A s)%nat -> Qbi U s a <= Qbi V s a.
Proof.
  intros U V s a H Hs Ha. unfold Qbi. apply Rplus_le_compat_l, Rmult_le_compat_l; [lra|].
  apply bsum_le. intros s' Hs'. apply Rmult_le_compat_l; [apply P_nonneg; auto | apply H; auto].
Qed.

Theorem backward_induction_optimal : forall sigma, mpolicy N A T sigma ->
  forall m, (m <= T)%nat -> vle N (Vpol sigma m) (Vbi m).
Proof.
  intros sigma Hs m. induction m as [|m IH]; intros Hm s Hsn; simpl; [lra|].
  destruct (Hs (T - S m)%nat ltac:(lia) s Hsn) as [Hp H1].
  apply Rle_trans with (bsum (A s) (fun a => sigma (T - S m)%nat s a * Qbi (Vbi m) s a)).
  - apply bsum_le. intros a Ha. apply Rmult_le_compat_l; [auto|]. apply Qbi_mono; auto. apply IH; lia.
  - apply convex_le_bmax; auto.
Qed.

Theorem backward_induction_attained : forall m, (m <= T)%nat -> veq N (Vpol (det bi_policy) m) (Vbi m).
Proof.
  intros m. induction m as [|m IH]; intros Hm s Hsn; simpl; [reflexivity|].
  unfold det at 1. unfold bi_policy at 1.
  replace (pred (T - (T - S m)))%nat with m by lia.
  destruct (bargmax_spec (A s) (Qbi (Vbi m) s)) as [Hle Heq].
  rewrite (bsum_ind (A s) (bargmax (A s) (Qbi (Vbi m) s)) (fun a => Qbi (Vpol (det bi_policy) m) s a) Hle).
  rewrite (Qbi_ext _ _ s _ (IH ltac:(lia))). exact Heq.
Qed.

(** The deterministic backward-induction policy is a Markov policy. *)
Lemma bi_policy_mdet : mdet N A T bi_policy.
Proof. intros k s Hk Hs. apply bargmax_spec. Qed.
End BI.
