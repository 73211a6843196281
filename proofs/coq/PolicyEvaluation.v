(** * PolicyEvaluation: the residual bound behind every LU and BiCGSTAB answer
    (proofs/policy_evaluation.md)

    For a stochastic policy [pi] with fixed point [V^pi = T_pi V^pi], and ANY vector [V]
    (however computed), the residual [e = r_pi + g P_pi V - V] bounds the error. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

Section Evaluation.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation Tpi := (Tpi N A P r g).
Variable pi : nat -> nat -> R.
Hypothesis pi_policy : policy N A pi.
Variable Vpi : vec.
Hypothesis Vpi_fixed : fixed_point N (Tpi pi) Vpi.

(** The residual [e = r_pi + g P_pi V - V], in the matrix form the solvers use. *)
Definition residual (V : vec) : vec :=
  fun s => r_pi A r pi s + g * bsum N (fun s' => P_pi A P pi s s' * V s') - V s.

Lemma residual_is_Tpi : forall V, veq N (residual V) (vsub (Tpi pi V) V).
Proof. intros V s Hs. unfold residual, vsub. rewrite Tpi_matrix_form. reflexivity. Qed.

Let Tpc := Tpi_contraction N A P r g g_range P_nonneg P_row_sum pi pi_policy.

(** Item 1: [||V - V^pi|| <= ||r_pi + g P_pi V - V|| / (1-g)]. *)
Theorem policy_evaluation_residual_bound : forall V,
  norm N (vsub V Vpi) <= norm N (residual V) / (1 - g).
Proof.
  intros V. replace (norm N (residual V)) with (norm N (vsub (Tpi pi V) V)).
  - apply (residual_bound N g g_range (Tpi pi) Tpc Vpi Vpi_fixed).
  - unfold norm. apply bmax_ext. intros s Hs. rewrite residual_is_Tpi; auto.
Qed.

(** Item 1, componentwise: [min e/(1-g) <= V^pi - V <= max e/(1-g)]. *)
Theorem policy_evaluation_residual_componentwise : forall V s, (s <= N)%nat ->
  vmin N (residual V) / (1 - g) <= Vpi s - V s <= vmax N (residual V) / (1 - g).
Proof.
  intros V s Hs.
  destruct (residual_componentwise N g g_range (Tpi pi)
              (Tpi_monotone N A P r g g_range P_nonneg pi pi_policy)
              (Tpi_shift N A P r g P_row_sum pi pi_policy) Vpi Vpi_fixed V s Hs) as [H1 H2].
  assert (E1 : vmin N (vsub (Tpi pi V) V) = vmin N (residual V)).
  { unfold vmin, bmin. f_equal. apply bmax_ext. intros i Hi. rewrite residual_is_Tpi; auto. }
  assert (E2 : vmax N (vsub (Tpi pi V) V) = vmax N (residual V)).
  { unfold vmax. apply bmax_ext. intros i Hi. rewrite residual_is_Tpi; auto. }
  rewrite E1 in H1. rewrite E2 in H2. lra.
Qed.

(** The crate's reported bound [(e_hat + A0)/(1-g)]: valid whenever the true residual norm is
    at most the computed one plus the rounding allowance (the floating-point claim
    [||e|| <= e_hat + A0] is the part left to prose). *)
Theorem policy_evaluation_reported_bound : forall V e_hat A0,
  norm N (residual V) <= e_hat + A0 -> norm N (vsub V Vpi) <= (e_hat + A0) / (1 - g).
Proof.
  intros V e_hat A0 H. eapply Rle_trans; [apply policy_evaluation_residual_bound|].
  unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra | exact H].
Qed.

(** Item 2 (polishing): [V' = r_pi + g P_pi V] has residual at most [g] times that of [V]. *)
Theorem polishing_contracts_residual : forall V,
  norm N (residual (Tpi pi V)) <= g * norm N (residual V).
Proof.
  intros V.
  replace (norm N (residual (Tpi pi V))) with (norm N (vsub (Tpi pi (Tpi pi V)) (Tpi pi V))).
  - replace (norm N (residual V)) with (norm N (vsub (Tpi pi V) V)).
    + apply Tpc.
    + unfold norm. apply bmax_ext. intros s Hs. rewrite residual_is_Tpi; auto.
  - unfold norm. apply bmax_ext. intros s Hs. rewrite residual_is_Tpi; auto.
Qed.
End Evaluation.

(** The same bound for a deterministic policy [d] (the crate's usual case), whose operator is
    [T_d V = r(., d .) + g P(.|., d .) V]. *)
Section Deterministic.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Variable d : nat -> nat.
Hypothesis d_policy : det_policy N A d.
Variable Vd : vec.
Hypothesis Vd_fixed : fixed_point N (Td N P r g d) Vd.

Definition residual_det (V : vec) : vec :=
  fun s => r s (d s) + g * bsum N (fun s' => P s (d s) s' * V s') - V s.

Theorem det_policy_evaluation_residual_bound : forall V,
  norm N (vsub V Vd) <= norm N (residual_det V) / (1 - g).
Proof.
  intros V. replace (norm N (residual_det V)) with (norm N (vsub (Td N P r g d V) V)) by reflexivity.
  apply (residual_bound N g g_range (Td N P r g d)
           (Td_contraction N A P r g g_range P_nonneg P_row_sum d d_policy) Vd Vd_fixed).
Qed.
End Deterministic.
