(** * Shaping: potential-based reward shaping (proofs/shaping_invariance.md items 1–3)

    Shaped expected reward [r'(s,a) = r(s,a) + g (P Phi)(s,a) - Phi(s)]
    ([measure::shaping::shaped_rewards]).  Then V'^pi = V^pi - Phi, Q' = Q - Phi(s),
    V'* = V* - Phi, the greedy (in particular the lowest-index greedy) policies coincide, and
    the soft values shift the same way with identical soft-optimal policies. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon MultiplicativeWeights SoftValueIteration.
Open Scope R_scope.

Section Shaping.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Variable Phi : vec.

Definition shaped (s a : nat) : R := r s a + g * bsum N (fun x => P s a x * Phi x) - Phi s.

(** [Q'_(V - Phi)(s,a) = Q_V(s,a) - Phi(s)] for every V. *)
Lemma Q_shaped : forall V s a, Q N P shaped g (vsub V Phi) s a = Q N P r g V s a - Phi s.
Proof.
  intros V s a. unfold Q, shaped, vsub.
  rewrite (bsum_ext N (fun s' => P s a s' * (V s' - Phi s')) (fun x => P s a x * V x - P s a x * Phi x)) by (intros; ring).
  rewrite bsum_minus. ring.
Qed.

(** Item 1: [V'^pi = V^pi - Phi], [Q'^pi = Q^pi - Phi(s)]. *)
Theorem shaping_policy_values : forall pi Vpi, policy N A pi ->
  fixed_point N (Tpi N A P r g pi) Vpi -> fixed_point N (Tpi N A P shaped g pi) (vsub Vpi Phi).
Proof.
  intros pi Vpi Hpi HV s Hs. destruct (Hpi s Hs) as [_ H1]. unfold Tpi.
  rewrite (bsum_ext (A s) _ (fun a => pi s a * Q N P r g Vpi s a - pi s a * Phi s)) by (intros; rewrite Q_shaped; ring).
  rewrite bsum_minus, bsum_scal_r, H1. unfold vsub. rewrite <- (HV s Hs). unfold Tpi. ring.
Qed.

(** Item 2: [V'* = V* - Phi]; the greedy policies of [V*] (for r) and of [V* - Phi] (for r')
    are the same, in particular the lowest-index one. *)
Theorem shaping_optimal_values : forall Vstar, fixed_point N (T N A P r g) Vstar ->
  fixed_point N (T N A P shaped g) (vsub Vstar Phi).
Proof.
  intros Vstar HV s Hs. unfold T at 1.
  rewrite (bmax_ext (A s) _ (fun a => Q N P r g Vstar s a + - Phi s)) by (intros; rewrite Q_shaped; ring).
  rewrite bmax_shift. unfold vsub. rewrite <- (HV s Hs). unfold T. ring.
Qed.

Theorem shaping_greedy_same : forall V d, greedy N A P r g V d <-> greedy N A P shaped g (vsub V Phi) d.
Proof.
  intros V d. unfold greedy, Td, T. split; intros [Hd Hg]; split; auto; intros s Hs.
  - rewrite Q_shaped, (bmax_ext (A s) _ (fun a => Q N P r g V s a + - Phi s)) by (intros; rewrite Q_shaped; ring).
    rewrite bmax_shift, (Hg s Hs). ring.
  - specialize (Hg s Hs). cbv beta in Hg. rewrite Q_shaped, (bmax_ext (A s) _ (fun a => Q N P r g V s a + - Phi s)) in Hg
      by (intros; rewrite Q_shaped; ring).
    rewrite bmax_shift in Hg. lra.
Qed.

Theorem shaping_lowest_index_same : forall V s,
  greedy_lowest N A P shaped g (vsub V Phi) s = greedy_lowest N A P r g V s.
Proof.
  intros V s. unfold greedy_lowest.
  assert (E : forall k, bargmax k (Q N P shaped g (vsub V Phi) s) = bargmax k (Q N P r g V s)).
  { induction k; simpl; [reflexivity|].
    rewrite IHk. rewrite Q_shaped.
    rewrite (bmax_ext k _ (fun a => Q N P r g V s a + - Phi s)) by (intros; rewrite Q_shaped; ring).
    rewrite bmax_shift.
    destruct (Rle_dec (Q N P r g V s (S k) - Phi s) (bmax k (Q N P r g V s) + - Phi s));
      destruct (Rle_dec (Q N P r g V s (S k)) (bmax k (Q N P r g V s))); auto; exfalso; lra. }
  apply E.
Qed.

(** Item 3 (soft): [V'_alpha = V_alpha - Phi], and the soft-optimal policies
    [exp((Q_alpha(s,a) - V_alpha(s))/alpha)] coincide. *)
Variable alpha : R.
Hypothesis alpha_pos : 0 < alpha.

Theorem shaping_soft_values : forall Va, fixed_point N (Tsoft N A P r g alpha) Va ->
  fixed_point N (Tsoft N A P shaped g alpha) (vsub Va Phi).
Proof.
  intros Va HV s Hs. unfold Tsoft at 1. unfold lse at 1.
  rewrite (bsum_ext (A s) (fun a => exp (Q N P shaped g (vsub Va Phi) s a / alpha))
             (fun a => exp ((Q N P r g Va s a + - Phi s) / alpha))) by (intros; rewrite Q_shaped; f_equal; f_equal; ring).
  change (alpha * ln (bsum (A s) (fun a => exp ((Q N P r g Va s a + - Phi s) / alpha))))
    with (lse alpha (A s) (fun a => Q N P r g Va s a + - Phi s)).
  rewrite lse_shift by auto. unfold vsub. rewrite <- (HV s Hs). unfold Tsoft. ring.
Qed.

Theorem shaping_soft_policy_same : forall Va s a,
  exp ((Q N P shaped g (vsub Va Phi) s a - vsub Va Phi s) / alpha) = exp ((Q N P r g Va s a - Va s) / alpha).
Proof. intros. rewrite Q_shaped. unfold vsub. f_equal. f_equal. ring. Qed.
End Shaping.
