(** * ValueIteration: a priori and a posteriori bounds and the sup-norm stopping rule
    (proofs/value_iteration_error.md, proofs/greedy_policy_loss.md (c))

    Jacobi value iteration: [V_(k+1) = T V_k] from any [V_0], i.e. [V_k = iter k T V_0]. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section VI.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation T := (T N A P r g).
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.

Let Tc := T_contraction N A P r g g_range P_nonneg P_row_sum.

(** A priori: [||V_k - V*|| <= g^k ||V_0 - V*|| <= g^k ||V_1 - V_0||/(1-g)]. *)
Theorem vi_a_priori : forall V0 k,
  norm N (vsub (iter k T V0) Vstar) <= g ^ k * norm N (vsub V0 Vstar) /\
  g ^ k * norm N (vsub V0 Vstar) <= g ^ k * norm N (vsub (T V0) V0) / (1 - g).
Proof. intros. apply (a_priori_bound N g g_range T Tc Vstar Vstar_fixed). Qed.

(** A posteriori: [||V_(k+1) - V*|| <= g/(1-g) ||V_(k+1) - V_k||]. *)
Theorem vi_a_posteriori : forall V0 k,
  norm N (vsub (iter (S k) T V0) Vstar) <= g / (1 - g) * norm N (vsub (iter (S k) T V0) (iter k T V0)).
Proof. intros. simpl. apply (a_posteriori_bound N g g_range T Tc Vstar Vstar_fixed). Qed.

(** The sup-norm stopping rule of issue 16 / Puterman (1994) Thm 6.3.1:
    [||V_(k+1) - V_k|| <= eps (1-g)/(2g)] (g > 0) implies [||V_(k+1) - V*|| <= eps/2]. *)
Theorem vi_sup_norm_stopping_rule : forall V0 k eps, 0 < g ->
  norm N (vsub (iter (S k) T V0) (iter k T V0)) <= eps * (1 - g) / (2 * g) ->
  norm N (vsub (iter (S k) T V0) Vstar) <= eps / 2.
Proof.
  intros V0 k eps Hg H. eapply Rle_trans; [apply vi_a_posteriori|].
  assert (0 <= g / (1 - g)) by (apply c_nonneg; lra).
  eapply Rle_trans; [apply Rmult_le_compat_l; [exact H0 | exact H]|].
  right. field. lra.
Qed.

(** The library's in-loop form of the same rule ([StoppingRule::SupNorm]):
    [slack + g/(1-g) ||T w - w|| <= eps] implies [||T w - V*|| <= eps] for any slack >= 0. *)
Theorem vi_sup_norm_rule_library : forall w slack eps, 0 <= slack ->
  slack + g / (1 - g) * norm N (vsub (T w) w) <= eps -> norm N (vsub (T w) Vstar) <= eps.
Proof.
  intros w slack eps Hs He. pose proof (a_posteriori_bound N g g_range T Tc Vstar Vstar_fixed w). lra.
Qed.
End VI.
