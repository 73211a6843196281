(** * SoftValueIteration: the soft Bellman operator (proofs/soft_value_iteration.md items 1, 2, 4)

    [lse_alpha(y) = alpha ln sum_a exp(y_a/alpha)], [(T_alpha V)(s) = lse_alpha(Q_V(s,.))].
    T_alpha is monotone and shift-equivariant, hence a g-contraction with a unique fixed point
    V_alpha; soft VI's a posteriori bound and MacQueen's bounds hold with T_alpha; and
    [V* <= V_alpha <= V* + alpha ln(Amax+1)/(1-g)] when every state has at most Amax+1 actions. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon MultiplicativeWeights.
Open Scope R_scope.

Lemma exp_le_mono : forall x y, x <= y -> exp x <= exp y.
Proof. intros x y [H|H]; [left; apply exp_increasing; auto | right; subst; reflexivity]. Qed.

Section LSE.
Variable alpha : R.
Hypothesis alpha_pos : 0 < alpha.

Definition lse (k : nat) (y : nat -> R) : R := alpha * ln (bsum k (fun a => exp (y a / alpha))).

Lemma lse_sum_pos : forall k y, 0 < bsum k (fun a => exp (y a / alpha)).
Proof.
  intros k y. eapply Rlt_le_trans; [apply (exp_pos (y 0%nat / alpha))|].
  apply (bsum_ge_elem k (fun a => exp (y a / alpha)) 0); [intros; apply Rlt_le, exp_pos | lia].
Qed.

Lemma lse_mono : forall k y y', (forall a, (a <= k)%nat -> y a <= y' a) -> lse k y <= lse k y'.
Proof.
  intros k y y' H. unfold lse. apply Rmult_le_compat_l; [lra|].
  apply ln_le_mono; [apply lse_sum_pos|]. apply bsum_le. intros a Ha. apply exp_le_mono.
  unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra | auto].
Qed.

Lemma lse_shift : forall k y c, lse k (fun a => y a + c) = lse k y + c.
Proof.
  intros k y c. unfold lse.
  rewrite (bsum_ext k _ (fun a => exp (y a / alpha) * exp (c / alpha)))
    by (intros; rewrite <- exp_plus; f_equal; field; lra).
  rewrite bsum_scal_r, ln_mult, ln_exp by (apply lse_sum_pos || apply exp_pos). field. lra.
Qed.

(** [max y <= lse y <= max y + alpha ln(k+1)]. *)
Lemma lse_bounds : forall k y, bmax k y <= lse k y <= bmax k y + alpha * ln (INR (S k)).
Proof.
  intros k y. destruct (bmax_attained k y) as [i [Hi Ei]]. split.
  - unfold lse. rewrite Ei.
    assert (H : y i / alpha <= ln (bsum k (fun a => exp (y a / alpha)))).
    { rewrite <- (ln_exp (y i / alpha)). apply ln_le_mono; [apply exp_pos|].
      apply (bsum_ge_elem k (fun a => exp (y a / alpha)) i); [intros; apply Rlt_le, exp_pos | exact Hi]. }
    apply Rmult_le_compat_l with (r := alpha) in H; [| lra].
    replace (alpha * (y i / alpha)) with (y i) in H by (field; lra). exact H.
  - unfold lse.
    assert (H : bsum k (fun a => exp (y a / alpha)) <= INR (S k) * exp (bmax k y / alpha)).
    { rewrite <- bsum_one, <- bsum_scal_r. apply bsum_le. intros a Ha. rewrite Rmult_1_l.
      apply exp_le_mono. unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
      apply bmax_ge; auto. }
    assert (HK : 0 < INR (S k)) by (apply lt_0_INR; lia).
    pose proof (ln_le_mono _ _ (lse_sum_pos k y) H) as H2.
    rewrite ln_mult, ln_exp in H2 by (auto; apply exp_pos).
    apply Rmult_le_compat_l with (r := alpha) in H2; [| lra].
    replace (alpha * (ln (INR (S k)) + bmax k y / alpha)) with (bmax k y + alpha * ln (INR (S k))) in H2
      by (field; lra). exact H2.
Qed.
End LSE.

Section Soft.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Variable alpha : R.
Hypothesis alpha_pos : 0 < alpha.

Local Notation T := (T N A P r g).
Local Notation Q := (Q N P r g).

Definition Tsoft (V : vec) : vec := fun s => lse alpha (A s) (Q V s).

Lemma Q_mono' : forall U V s a, vle N U V -> (s <= N)%nat -> (a <= A s)%nat -> Q U s a <= Q V s a.
Proof.
  intros U V s a H Hs Ha. unfold Bellman.Q. apply Rplus_le_compat_l, Rmult_le_compat_l; [lra|].
  apply bsum_le. intros s' Hs'. apply Rmult_le_compat_l; [apply P_nonneg; auto | apply H; auto].
Qed.

(** ** Item 1 *)
Theorem Tsoft_monotone : monotone N Tsoft.
Proof. intros U V H s Hs. unfold Tsoft. apply lse_mono; auto. intros a Ha. apply Q_mono'; auto. Qed.

Theorem Tsoft_shift : shift_equivariant N g Tsoft.
Proof.
  intros V c s Hs. unfold Tsoft, cadd at 2.
  rewrite <- (lse_shift alpha alpha_pos (A s) (Q V s) (g * c)).
  unfold lse.
  rewrite (bsum_ext (A s) (fun a => exp (Q (cadd V c) s a / alpha)) (fun a => exp ((Q V s a + g * c) / alpha)));
    [reflexivity|].
  intros a Ha. rewrite (Q_shift N A P r g P_row_sum V c s a Hs Ha). reflexivity.
Qed.

Theorem Tsoft_contraction : contraction N g Tsoft.
Proof. apply mono_shift_contraction; [apply Tsoft_monotone | apply Tsoft_shift]. Qed.

Theorem Tsoft_fixed_point_exists : exists Va, fixed_point N Tsoft Va.
Proof.
  destruct (fixed_point_exists N g g_range Tsoft Tsoft_contraction (fun _ => 0)) as [Vs [H _]].
  exists Vs; exact H.
Qed.

Theorem Tsoft_fixed_point_unique : forall U V, fixed_point N Tsoft U -> fixed_point N Tsoft V -> veq N U V.
Proof. exact (fixed_point_unique N g g_range Tsoft Tsoft_contraction). Qed.

Variable Valpha : vec.
Hypothesis Valpha_fixed : fixed_point N Tsoft Valpha.

(** ** Item 2: soft VI's a posteriori bound and MacQueen's bounds with T_alpha *)
Theorem soft_a_posteriori : forall V,
  norm N (vsub (Tsoft V) Valpha) <= g / (1 - g) * norm N (vsub (Tsoft V) V).
Proof. apply (a_posteriori_bound N g g_range Tsoft Tsoft_contraction Valpha Valpha_fixed). Qed.

Theorem soft_macqueen : forall V s, (s <= N)%nat ->
  Tsoft V s + g / (1 - g) * vmin N (vsub (Tsoft V) V) <= Valpha s /\
  Valpha s <= Tsoft V s + g / (1 - g) * vmax N (vsub (Tsoft V) V).
Proof.
  intros V s Hs. split.
  - apply (macqueen_lower_abstract N g g_range Tsoft Tsoft_monotone Tsoft_shift Valpha Valpha_fixed V s Hs).
  - apply (macqueen_upper_abstract N g g_range Tsoft Tsoft_monotone Tsoft_shift Valpha Valpha_fixed V s Hs).
Qed.

(** ** Item 4: [V* <= V_alpha <= V* + alpha ln(Amax+1)/(1-g)] *)
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.
Variable Amax : nat.
Hypothesis A_le : forall s, (s <= N)%nat -> (A s <= Amax)%nat.

Theorem soft_vs_hard : forall s, (s <= N)%nat ->
  Vstar s <= Valpha s <= Vstar s + alpha * ln (INR (S Amax)) / (1 - g).
Proof.
  set (b := alpha * ln (INR (S Amax))).
  assert (Hb : forall V s, (s <= N)%nat -> T V s <= Tsoft V s <= T V s + b).
  { intros V s Hs. unfold Tsoft, Bellman.T. destruct (lse_bounds alpha alpha_pos (A s) (Q V s)) as [H1 H2].
    split; [exact H1|]. eapply Rle_trans; [exact H2|]. apply Rplus_le_compat_l.
    apply Rmult_le_compat_l; [lra|]. apply ln_le_mono; [apply lt_0_INR; lia|].
    apply le_INR. specialize (A_le s Hs). lia. }
  assert (Hb0 : 0 <= b).
  { unfold b. apply Rmult_le_pos; [lra|]. rewrite <- ln_1. apply ln_le_mono; [lra|].
    replace 1 with (INR 1) by reflexivity. apply le_INR. lia. }
  intros s Hs. split.
  - (* V* = T V* <= T_alpha V*, so V* is a subsolution of T_alpha *)
    apply (subsolution_le_fixed_point N g g_range Tsoft Tsoft_monotone Tsoft_shift Valpha Valpha_fixed); auto.
    intros i Hi. rewrite <- (Vstar_fixed i Hi) at 1. apply Hb; auto.
  - (* W = V_alpha - b/(1-g) satisfies W <= T W *)
    set (W := cadd Valpha (- (b / (1 - g)))).
    assert (HW : vle N W (T W)).
    { intros i Hi. unfold W. rewrite (T_shift N A P r g P_row_sum Valpha _ i Hi). unfold cadd.
      destruct (Hb Valpha i Hi) as [_ H2]. rewrite (Valpha_fixed i Hi) in H2.
      replace (- (b / (1 - g))) with (- b - g * (b / (1 - g))) at 1 by (field; lra). lra. }
    pose proof (T_subsolution N A P r g g_range P_nonneg P_row_sum Vstar Vstar_fixed W HW s Hs).
    unfold W, cadd in H. unfold Rdiv in *. lra.
Qed.
End Soft.
