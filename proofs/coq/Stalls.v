(** * Stalls: when a non-improving bound may be called a floor
    (proofs/value_iteration_error.md, "Stalls"; src/plan/stopping.rs, [check_floor])

    Computed iterates [X (k+1) = F (X k) + eta_k] with [||eta_k|| <= e] (each computed backup
    within [e] of the exact backup of the vector it reads).  Then
    1. (sup norm, any g-contraction F) [||D_(k+1)|| <= g ||D_k|| + 2e], [D_k = X (k+1) - X k];
    2. (span, F monotone and shift-equivariant, e.g. Jacobi's T) [sp(D_(k+1)) <= g sp(D_k) + 4e];
    so while the statistic exceeds [kappa e/(1-g)] (kappa = 2, resp. 4) it strictly decreases. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators MacQueen.
Open Scope R_scope.

Section Stalls.
Variable N : nat.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Variable F : vec -> vec.
Variable X : nat -> vec.
Variable e : R.
Hypothesis X_step : forall k, norm N (vsub (X (S k)) (F (X k))) <= e.

Let D k := vsub (X (S k)) (X k).

Theorem stall_sup_norm : contraction N g F ->
  forall k, norm N (D (S k)) <= g * norm N (D k) + 2 * e.
Proof.
  intros Hc k. unfold D.
  eapply Rle_trans; [apply (norm_triangle N _ (F (X (S k))))|].
  eapply Rle_trans; [apply Rplus_le_compat_l, (norm_triangle N _ (F (X k)))|].
  pose proof (X_step (S k)). pose proof (X_step k). pose proof (Hc (X (S k)) (X k)).
  rewrite (norm_sub_sym N (F (X k)) (X (S k))) in *. lra.
Qed.

(** For a monotone, shift-equivariant F: [F u - F w] lies in [[g min(u-w), g max(u-w)]]. *)
Lemma mono_shift_range : monotone N F -> shift_equivariant N g F -> forall u w s, (s <= N)%nat ->
  g * vmin N (vsub u w) <= F u s - F w s <= g * vmax N (vsub u w).
Proof.
  intros Hm Hs u w s Hsn. split.
  - assert (H : vle N (cadd w (vmin N (vsub u w))) u).
    { intros i Hi. unfold cadd. pose proof (vmin_le_sub N u w i Hi). lra. }
    pose proof (Hm _ _ H s Hsn). rewrite (Hs w _ s Hsn) in H0. unfold cadd in H0. lra.
  - assert (H : vle N u (cadd w (vmax N (vsub u w)))).
    { intros i Hi. unfold cadd. pose proof (vmax_ge_sub N u w i Hi). lra. }
    pose proof (Hm _ _ H s Hsn). rewrite (Hs w _ s Hsn) in H0. unfold cadd in H0. lra.
Qed.

(** Span contraction with modulus g: [sp(F u - F w) <= g sp(u - w)]. *)
Theorem span_contraction : monotone N F -> shift_equivariant N g F ->
  forall u w, span N (vsub (F u) (F w)) <= g * span N (vsub u w).
Proof.
  intros Hm Hs u w. unfold span.
  assert (H1 : vmax N (vsub (F u) (F w)) <= g * vmax N (vsub u w)).
  { apply bmax_le. intros i Hi. apply (mono_shift_range Hm Hs u w i Hi). }
  assert (H2 : g * vmin N (vsub u w) <= vmin N (vsub (F u) (F w))).
  { apply bmin_ge. intros i Hi. apply (mono_shift_range Hm Hs u w i Hi). }
  lra.
Qed.

Lemma span_add_le : forall a b, span N (fun s => a s + b s) <= span N a + span N b.
Proof.
  intros a b. unfold span, vmax, vmin.
  assert (bmax N (fun s => a s + b s) <= bmax N a + bmax N b).
  { apply bmax_le. intros i Hi. pose proof (bmax_ge N a i Hi). pose proof (bmax_ge N b i Hi). lra. }
  assert (bmin N a + bmin N b <= bmin N (fun s => a s + b s)).
  { apply bmin_ge. intros i Hi. pose proof (bmin_le N a i Hi). pose proof (bmin_le N b i Hi). lra. }
  lra.
Qed.

Theorem stall_span : monotone N F -> shift_equivariant N g F ->
  forall k, span N (D (S k)) <= g * span N (D k) + 4 * e.
Proof.
  intros Hm Hs k. unfold D.
  set (eta1 := vsub (X (S (S k))) (F (X (S k)))). set (eta0 := vsub (X (S k)) (F (X k))).
  assert (E : span N (vsub (X (S (S k))) (X (S k)))
            = span N (fun s => vsub (F (X (S k))) (F (X k)) s + vsub eta1 eta0 s)).
  { assert (Hv : veq N (vsub (X (S (S k))) (X (S k)))
                      (fun s => vsub (F (X (S k))) (F (X k)) s + vsub eta1 eta0 s))
      by (intros i Hi; unfold eta1, eta0, vsub; ring).
    unfold span. rewrite (vmax_ext N _ _ Hv), (vmin_ext N _ _ Hv). reflexivity. }
  rewrite E. eapply Rle_trans; [apply span_add_le|].
  pose proof (span_contraction Hm Hs (X (S k)) (X k)).
  assert (span N (vsub eta1 eta0) <= 4 * e).
  { eapply Rle_trans; [apply span_le_2norm|].
    pose proof (norm_triangle N eta1 (fun _ => 0) eta0).
    assert (norm N (vsub eta1 (fun _ => 0)) <= e).
    { replace (norm N (vsub eta1 (fun _ => 0))) with (norm N eta1)
        by (unfold norm, vsub; apply bmax_ext; intros; f_equal; ring). apply X_step. }
    assert (norm N (vsub (fun _ => 0) eta0) <= e).
    { replace (norm N (vsub (fun _ => 0) eta0)) with (norm N eta0).
      - apply X_step.
      - unfold norm, vsub. apply bmax_ext. intros. rewrite <- Rabs_Ropp. f_equal. ring. }
    lra. }
  lra.
Qed.

(** The floor: while the statistic [d] exceeds [kappa e/(1-g)], the next one
    ([<= g d + kappa e]) is strictly smaller. *)
Theorem stall_floor : forall d kappa, 0 <= kappa -> kappa * e / (1 - g) < d -> g * d + kappa * e < d.
Proof.
  intros d kappa Hk H. apply Rmult_lt_compat_r with (r := 1 - g) in H; [|lra].
  unfold Rdiv in H. rewrite Rmult_assoc, Rinv_l, Rmult_1_r in H by lra. lra.
Qed.
End Stalls.
