(** * Operators: vectors on a finite state set, the sup norm, and abstract Bellman-like operators

    A value vector is a function [nat -> R]; only its entries at the states [0..N] matter.
    Vector (in)equalities are componentwise on [0..N].  An operator [F : vec -> vec] is
    - [monotone] if [U <= V] implies [F U <= F V];
    - [shift_equivariant] (with discount [g]) if [F (V + c 1) = F V + g c 1];
    - a [contraction] (modulus [g]) if [||F U - F V|| <= g ||U - V||] in the sup norm.
    The Bellman optimality operator T and every policy operator T^pi are monotone and
    shift-equivariant (file Bellman.v).  Every theorem of this file is proved once for such
    an abstract operator and then instantiated. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim.
Open Scope R_scope.

Definition vec := nat -> R.

Section Vectors.
Variable N : nat.   (** the states are 0..N *)

(** Componentwise order and equality on the states. *)
Definition vle (U V : vec) := forall s, (s <= N)%nat -> U s <= V s.
Definition veq (U V : vec) := forall s, (s <= N)%nat -> U s = V s.

(** [V + c 1] and [U - V]. *)
Definition cadd (V : vec) (c : R) : vec := fun s => V s + c.
Definition vsub (U V : vec) : vec := fun s => U s - V s.

(** Sup norm, maximum, minimum and span over the states. *)
Definition norm (V : vec) : R := bmax N (fun s => Rabs (V s)).
Definition vmax (V : vec) : R := bmax N V.
Definition vmin (V : vec) : R := bmin N V.
Definition span (V : vec) : R := vmax V - vmin V.

Lemma norm_ge : forall V s, (s <= N)%nat -> Rabs (V s) <= norm V.
Proof. intros V s Hs. apply (bmax_ge N (fun s => Rabs (V s))); auto. Qed.

Lemma norm_le : forall V M, (forall s, (s <= N)%nat -> Rabs (V s) <= M) -> norm V <= M.
Proof. intros V M H. apply bmax_le. auto. Qed.

Lemma norm_nonneg : forall V, 0 <= norm V.
Proof. intros V. eapply Rle_trans; [apply Rabs_pos | apply (norm_ge V 0); lia]. Qed.

Lemma norm_sub_sym : forall U V, norm (vsub U V) = norm (vsub V U).
Proof.
  intros U V. unfold norm, vsub. apply bmax_ext. intros i Hi. apply Rabs_minus_sym.
Qed.

Lemma norm_triangle : forall U V W, norm (vsub U W) <= norm (vsub U V) + norm (vsub V W).
Proof.
  intros U V W. apply norm_le. intros s Hs. unfold vsub.
  replace (U s - W s) with ((U s - V s) + (V s - W s)) by ring.
  eapply Rle_trans; [apply Rabs_triang|].
  apply Rplus_le_compat; apply (norm_ge (vsub _ _)); auto.
Qed.

Lemma norm_zero_veq : forall U V, norm (vsub U V) <= 0 -> veq U V.
Proof.
  intros U V H s Hs. pose proof (norm_ge (vsub U V) s Hs). change (vsub U V s) with (U s - V s) in H0.
  pose proof (Rle_abs (U s - V s)). pose proof (Rle_abs (- (U s - V s))).
  rewrite Rabs_Ropp in H2. lra.
Qed.

Lemma vle_norm : forall U V s, (s <= N)%nat -> U s <= V s + norm (vsub U V).
Proof.
  intros U V s Hs. pose proof (norm_ge (vsub U V) s Hs). change (vsub U V s) with (U s - V s) in H.
  pose proof (Rle_abs (U s - V s)). lra.
Qed.

Lemma vmax_ge : forall V s, (s <= N)%nat -> V s <= vmax V.
Proof. intros. apply bmax_ge; auto. Qed.

Lemma vmin_le : forall V s, (s <= N)%nat -> vmin V <= V s.
Proof. intros. apply bmin_le; auto. Qed.

Lemma vmax_ge_sub : forall U V s, (s <= N)%nat -> U s - V s <= vmax (vsub U V).
Proof. intros U V s Hs. apply (vmax_ge (vsub U V) s Hs). Qed.

Lemma vmin_le_sub : forall U V s, (s <= N)%nat -> vmin (vsub U V) <= U s - V s.
Proof. intros U V s Hs. apply (vmin_le (vsub U V) s Hs). Qed.

(** The span is at most twice the sup norm (item 4 of proofs/macqueen_bounds.md). *)
Theorem span_le_2norm : forall V, span V <= 2 * norm V.
Proof.
  intros V. unfold span, vmax, vmin.
  destruct (bmax_attained N V) as [i [Hi Ei]].
  destruct (bmin_attained N V) as [j [Hj Ej]].
  rewrite Ei, Ej.
  pose proof (norm_ge V i Hi). pose proof (norm_ge V j Hj).
  pose proof (Rle_abs (V i)). pose proof (Rle_abs (- V j)). rewrite Rabs_Ropp in H2. lra.
Qed.

(** Iterates: [iter k F V = F^k V]. *)
Fixpoint iter (k : nat) (F : vec -> vec) (V : vec) : vec :=
  match k with O => V | S k' => F (iter k' F V) end.

Section Abstract.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.

Definition monotone (F : vec -> vec) := forall U V, vle U V -> vle (F U) (F V).
Definition shift_equivariant (F : vec -> vec) :=
  forall V c, veq (F (cadd V c)) (cadd (F V) (g * c)).
Definition contraction (F : vec -> vec) :=
  forall U V, norm (vsub (F U) (F V)) <= g * norm (vsub U V).
Definition fixed_point (F : vec -> vec) (V : vec) := veq (F V) V.

Variable F : vec -> vec.

(** ** Monotone + shift-equivariant implies a g-contraction *)
Theorem mono_shift_contraction : monotone F -> shift_equivariant F -> contraction F.
Proof.
  intros Hm Hs U V.
  assert (Hd : forall X Y, vle (F X) (cadd (F Y) (g * norm (vsub X Y)))).
  { intros X Y s Hsn. rewrite <- (Hs Y _ s Hsn). apply Hm; auto.
    intros s' Hs'. unfold cadd. apply vle_norm; auto. }
  apply norm_le. intros s Hsn. change (vsub (F U) (F V) s) with (F U s - F V s). apply Rabs_le. split.
  - pose proof (Hd V U s Hsn). unfold cadd in H. rewrite norm_sub_sym in H. lra.
  - pose proof (Hd U V s Hsn). unfold cadd in H. lra.
Qed.

Lemma contraction_veq : contraction F -> forall U V, veq U V -> veq (F U) (F V).
Proof.
  intros Hc U V He. apply norm_zero_veq.
  eapply Rle_trans; [apply Hc|].
  assert (norm (vsub U V) <= 0).
  { apply norm_le. intros s Hs. unfold vsub. rewrite He by auto. rewrite Rminus_diag_eq, Rabs_R0; lra. }
  pose proof (norm_nonneg (vsub U V)). nra.
Qed.

(** ** Uniqueness of the fixed point *)
Theorem fixed_point_unique : contraction F ->
  forall U V, fixed_point F U -> fixed_point F V -> veq U V.
Proof.
  intros Hc U V HU HV. apply norm_zero_veq.
  assert (E : norm (vsub (F U) (F V)) = norm (vsub U V)).
  { unfold norm, vsub. apply bmax_ext. intros s Hs. rewrite HU, HV by auto. reflexivity. }
  pose proof (Hc U V). rewrite E in H. pose proof (norm_nonneg (vsub U V)). nra.
Qed.

(** ** Existence of the fixed point (Banach), via Cauchy sequences in R *)

Lemma iter_step : forall V0 k,
  contraction F ->
  norm (vsub (iter (S k) F V0) (iter k F V0)) <= g ^ k * norm (vsub (F V0) V0).
Proof.
  intros V0 k Hc. induction k.
  - simpl. lra.
  - simpl iter in *. eapply Rle_trans; [apply Hc|]. simpl pow.
    rewrite Rmult_assoc. apply Rmult_le_compat_l; [lra | exact IHk].
Qed.

Lemma iter_cauchy_bound : forall V0 k m,
  contraction F ->
  norm (vsub (iter (k + m) F V0) (iter k F V0)) <= g ^ k * norm (vsub (F V0) V0) / (1 - g).
Proof.
  intros V0 k m Hc. set (d := norm (vsub (F V0) V0)).
  assert (Hd : 0 <= d) by apply norm_nonneg.
  assert (H : norm (vsub (iter (k + m) F V0) (iter k F V0)) <= g ^ k * d * (1 - g ^ m) / (1 - g)).
  { induction m.
    - rewrite Nat.add_0_r. simpl.
      assert (norm (vsub (iter k F V0) (iter k F V0)) <= 0).
      { apply norm_le. intros. unfold vsub. rewrite Rminus_diag_eq, Rabs_R0; lra. }
      replace (g ^ k * d * (1 - 1) / (1 - g)) with 0 by (field; lra). lra.
    - eapply Rle_trans; [apply (norm_triangle _ (iter (k + m) F V0))|].
      replace (k + S m)%nat with (S (k + m)) by lia.
      pose proof (iter_step V0 (k + m) Hc). fold d in H.
      rewrite pow_add in H.
      replace (g ^ k * d * (1 - g ^ S m) / (1 - g))
        with (g ^ k * g ^ m * d + g ^ k * d * (1 - g ^ m) / (1 - g))
        by (simpl; field; lra).
      lra. }
  eapply Rle_trans; [exact H|].
  assert (0 <= g ^ k) by (apply pow_le; lra).
  assert (0 <= g ^ m) by (apply pow_le; lra).
  assert (0 <= g ^ k * d * g ^ m) by (apply Rmult_le_pos; [apply Rmult_le_pos|]; lra).
  unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|]. lra.
Qed.

(** g^k goes to 0. *)
Lemma pow_small : forall eps, 0 < eps -> exists K, forall k, (k >= K)%nat -> g ^ k < eps.
Proof.
  intros eps He. destruct (pow_lt_1_zero g) with eps as [K HK]; [rewrite Rabs_right; lra | auto|].
  exists K. intros k Hk. specialize (HK k Hk). rewrite Rabs_right in HK; auto.
  apply Rle_ge, pow_le; lra.
Qed.

(** A number bounded by C g^k for every k is 0. *)
Lemma zero_of_geometric : forall x C, (forall k, Rabs x <= C * g ^ k) -> x = 0.
Proof.
  intros x C H. destruct (Req_dec x 0) as [|Hne]; auto. exfalso.
  assert (Hx : 0 < Rabs x) by (apply Rabs_pos_lt; auto).
  assert (HC : 0 < C).
  { specialize (H O). simpl in H. lra. }
  destruct (pow_small (Rabs x / C)) as [K HK]. { apply Rdiv_lt_0_compat; auto. }
  specialize (HK K (le_n K)). specialize (H K).
  assert (C * g ^ K < Rabs x).
  { apply Rmult_lt_compat_l with (r := C) in HK; auto. unfold Rdiv in HK.
    replace (C * (Rabs x * / C)) with (Rabs x) in HK by (field; lra). exact HK. }
  lra.
Qed.

Theorem fixed_point_exists : contraction F -> forall V0 : vec,
  { Vs : vec | fixed_point F Vs /\
    forall k, norm (vsub (iter k F V0) Vs) <= g ^ k * norm (vsub (F V0) V0) / (1 - g) }.
Proof.
  intros Hc V0. set (d := norm (vsub (F V0) V0)).
  assert (Hd : 0 <= d) by apply norm_nonneg.
  (* coordinate sequences; [min s N] keeps every coordinate inside the state set *)
  set (u := fun s k => iter k F V0 (Nat.min s N)).
  assert (Hbound : forall s k m, (m >= k)%nat ->
             Rabs (u s m - u s k) <= g ^ k * d / (1 - g)).
  { intros s k m Hm. unfold u. replace m with (k + (m - k))%nat by lia.
    eapply Rle_trans; [| apply (iter_cauchy_bound V0 k (m - k) Hc)].
    apply (norm_ge (vsub _ _)). lia. }
  assert (Hcauchy : forall s, Cauchy_crit (u s)).
  { intros s eps He.
    destruct (pow_small (eps * (1 - g) / (d + 1))) as [K HK].
    { apply Rdiv_lt_0_compat; [apply Rmult_lt_0_compat|]; lra. }
    exists K. intros n m Hn Hm. unfold R_dist.
    assert (Hk : g ^ K * d / (1 - g) < eps).
    { specialize (HK K (le_n K)).
      assert (0 <= g ^ K) by (apply pow_le; lra).
      apply Rmult_lt_compat_r with (r := d + 1) in HK; [|lra].
      unfold Rdiv in *. replace (eps * (1 - g) * / (d + 1) * (d + 1)) with (eps * (1 - g)) in HK
        by (field; lra).
      apply Rmult_lt_reg_r with (1 - g); [lra|].
      replace (g ^ K * d * / (1 - g) * (1 - g)) with (g ^ K * d) by (field; lra). nra. }
    destruct (le_ge_dec n m).
    - rewrite Rabs_minus_sym.
      (* |u m - u n| <= g^n d/(1-g) <= g^K d/(1-g) *)
      eapply Rle_lt_trans; [apply Hbound; lia|].
      eapply Rle_lt_trans; [| exact Hk].
      unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
      apply Rmult_le_compat_r; auto.
      replace n with (K + (n - K))%nat by lia. rewrite pow_add.
      assert (0 <= g ^ K) by (apply pow_le; lra).
      assert (g ^ (n - K) <= 1) by (apply pow_le_one; lra). nra.
    - eapply Rle_lt_trans; [apply Hbound; lia|].
      eapply Rle_lt_trans; [| exact Hk].
      unfold Rdiv. apply Rmult_le_compat_r; [apply Rlt_le, Rinv_0_lt_compat; lra|].
      apply Rmult_le_compat_r; auto.
      replace m with (K + (m - K))%nat by lia. rewrite pow_add.
      assert (0 <= g ^ K) by (apply pow_le; lra).
      assert (g ^ (m - K) <= 1) by (apply pow_le_one; lra). nra. }
  set (Vs := fun s => proj1_sig (R_complete (u s) (Hcauchy s))).
  (* the limit keeps the Cauchy bound *)
  assert (Hlim : forall k s, (s <= N)%nat -> Rabs (iter k F V0 s - Vs s) <= g ^ k * d / (1 - g)).
  { intros k s Hs. unfold Vs. destruct (R_complete (u s) (Hcauchy s)) as [l Hl]. simpl.
    destruct (Rle_dec (Rabs (iter k F V0 s - l)) (g ^ k * d / (1 - g))) as [|Hn]; auto.
    exfalso. apply Rnot_le_lt in Hn.
    destruct (Hl (Rabs (iter k F V0 s - l) - g ^ k * d / (1 - g))) as [M HM]; [lra|].
    specialize (HM (Nat.max M k) (Nat.le_max_l _ _)). unfold R_dist in HM.
    specialize (Hbound s k (Nat.max M k) (Nat.le_max_r _ _)).
    unfold u in HM, Hbound. rewrite Nat.min_l in HM, Hbound by lia.
    pose proof (Rabs_triang (iter k F V0 s - iter (Nat.max M k) F V0 s)
                             (iter (Nat.max M k) F V0 s - l)).
    replace (iter k F V0 s - iter (Nat.max M k) F V0 s + (iter (Nat.max M k) F V0 s - l))
      with (iter k F V0 s - l) in H by ring.
    rewrite Rabs_minus_sym in Hbound. lra. }
  assert (Hnorm : forall k, norm (vsub (iter k F V0) Vs) <= g ^ k * d / (1 - g)).
  { intros k. apply norm_le. intros s Hs. apply Hlim; auto. }
  exists Vs. split; [|exact Hnorm].
  intros s Hs. apply Rminus_diag_uniq.
  apply zero_of_geometric with (C := 2 * d / (1 - g)). intros k.
  replace (F Vs s - Vs s) with ((F Vs s - F (iter k F V0) s) + (iter (S k) F V0 s - Vs s))
    by (simpl; ring).
  eapply Rle_trans; [apply Rabs_triang|].
  assert (H1 : Rabs (F Vs s - F (iter k F V0) s) <= g * (g ^ k * d / (1 - g))).
  { eapply Rle_trans; [apply (norm_ge (vsub (F Vs) (F (iter k F V0)))); auto|].
    eapply Rle_trans; [apply Hc|]. rewrite norm_sub_sym.
    apply Rmult_le_compat_l; [lra | apply Hnorm]. }
  pose proof (Hlim (S k) s Hs) as H2. simpl pow in H2.
  assert (0 <= g ^ k) by (apply pow_le; lra).
  assert (g * (g ^ k * d / (1 - g)) + g * g ^ k * d / (1 - g) <= 2 * d / (1 - g) * g ^ k).
  { unfold Rdiv. assert (0 < / (1 - g)) by (apply Rinv_0_lt_compat; lra).
    assert (0 <= g ^ k * d * / (1 - g)) by (apply Rmult_le_pos; [nra | lra]). nra. }
  lra.
Qed.

(** ** Comparison with the fixed point (BC-c of proofs/bellman_contraction.md) *)
Section Comparison.
Hypothesis Fmono : monotone F.
Hypothesis Fshift : shift_equivariant F.
Variable Vf : vec.
Hypothesis Vf_fixed : fixed_point F Vf.

(** [U <= F U] implies [U <= Vf]; no limit is needed: with [a = max (U - Vf)], [U <= Vf + a 1]
    gives [U <= F U <= Vf + g a 1], so [a <= g a], hence [a <= 0]. *)
Theorem subsolution_le_fixed_point : forall U, vle U (F U) -> vle U Vf.
Proof.
  intros U HU.
  set (a := vmax (vsub U Vf)).
  assert (H1 : vle U (cadd Vf a)).
  { intros s Hs. unfold cadd. pose proof (vmax_ge_sub U Vf s Hs). fold a in H. lra. }
  assert (H2 : vle U (cadd Vf (g * a))).
  { intros s Hs. eapply Rle_trans; [apply HU; auto|].
    pose proof (Fmono _ _ H1 s Hs). rewrite (Fshift Vf a s Hs) in H. unfold cadd in *.
    rewrite Vf_fixed in H by auto. exact H. }
  assert (Ha : a <= g * a).
  { destruct (bmax_attained N (vsub U Vf)) as [i [Hi Ei]]. fold (vmax (vsub U Vf)) in Ei. fold a in Ei.
    specialize (H2 i Hi). unfold cadd, vsub in *. lra. }
  assert (a <= 0) by nra.
  intros s Hs. specialize (H1 s Hs). unfold cadd in H1. lra.
Qed.

Theorem supersolution_ge_fixed_point : forall U, vle (F U) U -> vle Vf U.
Proof.
  intros U HU.
  set (a := vmax (vsub Vf U)).
  assert (H1 : vle Vf (cadd U a)).
  { intros s Hs. unfold cadd. pose proof (vmax_ge_sub Vf U s Hs). fold a in H. lra. }
  assert (H2 : vle Vf (cadd U (g * a))).
  { intros s Hs. rewrite <- (Vf_fixed s Hs).
    pose proof (Fmono _ _ H1 s Hs). rewrite (Fshift U a s Hs) in H. unfold cadd in *.
    specialize (HU s Hs). lra. }
  assert (Ha : a <= g * a).
  { destruct (bmax_attained N (vsub Vf U)) as [i [Hi Ei]]. fold (vmax (vsub Vf U)) in Ei. fold a in Ei.
    specialize (H2 i Hi). unfold cadd, vsub in *. lra. }
  assert (a <= 0) by nra.
  intros s Hs. specialize (H1 s Hs). unfold cadd in H1. lra.
Qed.

(** ** MacQueen's bounds for an abstract operator (proofs/macqueen_bounds.md item 1)
    With [D = F V - V] and [c = g/(1-g)]:
    [F V + c min D <= Vf <= F V + c max D], for every [V] (no sign condition). *)
Theorem macqueen_upper_abstract : forall V s, (s <= N)%nat ->
  Vf s <= F V s + g / (1 - g) * vmax (vsub (F V) V).
Proof.
  intros V.
  set (a := vmax (vsub (F V) V)). set (c := g / (1 - g)).
  set (W := cadd (F V) (c * a)).
  assert (HFV : vle (F V) (cadd V a)).
  { intros s Hs. unfold cadd. pose proof (vmax_ge_sub (F V) V s Hs). fold a in H. lra. }
  assert (HW : vle (F W) W).
  { intros s Hs. unfold W. rewrite (Fshift (F V) (c * a) s Hs). unfold cadd.
    pose proof (Fmono _ _ HFV s Hs). rewrite (Fshift V a s Hs) in H. unfold cadd in H.
    replace (g * (c * a)) with (c * a - g * a) by (unfold c; field; lra). lra. }
  intros s Hs. apply (supersolution_ge_fixed_point W HW s Hs).
Qed.

Theorem macqueen_lower_abstract : forall V s, (s <= N)%nat ->
  F V s + g / (1 - g) * vmin (vsub (F V) V) <= Vf s.
Proof.
  intros V.
  set (b := vmin (vsub (F V) V)). set (c := g / (1 - g)).
  set (W := cadd (F V) (c * b)).
  assert (HFV : vle (cadd V b) (F V)).
  { intros s Hs. unfold cadd. pose proof (vmin_le_sub (F V) V s Hs). fold b in H. lra. }
  assert (HW : vle W (F W)).
  { intros s Hs. unfold W. rewrite (Fshift (F V) (c * b) s Hs). unfold cadd.
    pose proof (Fmono _ _ HFV s Hs). rewrite (Fshift V b s Hs) in H. unfold cadd in H.
    replace (g * (c * b)) with (c * b - g * b) by (unfold c; field; lra). lra. }
  intros s Hs. apply (subsolution_le_fixed_point W HW s Hs).
Qed.

(** Componentwise residual bounds (proofs/policy_evaluation.md item 1, componentwise form):
    with [e = F V - V], [V + min e/(1-g) <= Vf <= V + max e/(1-g)]. *)
Theorem residual_componentwise : forall V s, (s <= N)%nat ->
  V s + vmin (vsub (F V) V) / (1 - g) <= Vf s /\
  Vf s <= V s + vmax (vsub (F V) V) / (1 - g).
Proof.
  intros V s Hs. split.
  - eapply Rle_trans; [| apply (macqueen_lower_abstract V s Hs)].
    pose proof (vmin_le_sub (F V) V s Hs).
    replace (vmin (vsub (F V) V) / (1 - g)) with
            (vmin (vsub (F V) V) + g / (1 - g) * vmin (vsub (F V) V)) by (field; lra).
    lra.
  - eapply Rle_trans; [apply (macqueen_upper_abstract V s Hs)|].
    pose proof (vmax_ge_sub (F V) V s Hs).
    replace (vmax (vsub (F V) V) / (1 - g)) with
            (vmax (vsub (F V) V) + g / (1 - g) * vmax (vsub (F V) V)) by (field; lra).
    lra.
Qed.
End Comparison.

(** ** Error bounds that need only the contraction *)
Section ContractionBounds.
Hypothesis Fc : contraction F.
Variable Vf : vec.
Hypothesis Vf_fixed : fixed_point F Vf.

Lemma norm_F_fixed : forall V, norm (vsub (F V) Vf) <= g * norm (vsub V Vf).
Proof.
  intros V. eapply Rle_trans; [| apply Fc].
  right. unfold norm, vsub. apply bmax_ext. intros s Hs. rewrite (Vf_fixed s Hs). reflexivity.
Qed.

(** Residual bound: [||V - Vf|| <= ||F V - V|| / (1-g)] (proofs/policy_evaluation.md item 1). *)
Theorem residual_bound : forall V, norm (vsub V Vf) <= norm (vsub (F V) V) / (1 - g).
Proof.
  intros V.
  pose proof (norm_triangle V (F V) Vf). pose proof (norm_F_fixed V).
  rewrite norm_sub_sym with (U := V) (V := F V) in H.
  apply Rmult_le_reg_r with (1 - g); [lra|].
  unfold Rdiv. rewrite Rmult_assoc, Rinv_l, Rmult_1_r by lra. nra.
Qed.

(** A posteriori bound: [||F V - Vf|| <= g/(1-g) ||F V - V||]
    (proofs/value_iteration_error.md, with V = V_k, F V = V_(k+1)). *)
Theorem a_posteriori_bound : forall V, norm (vsub (F V) Vf) <= g / (1 - g) * norm (vsub (F V) V).
Proof.
  intros V. eapply Rle_trans; [apply norm_F_fixed|].
  pose proof (residual_bound V). pose proof (norm_nonneg (vsub (F V) V)).
  unfold Rdiv in *. rewrite Rmult_assoc. apply Rmult_le_compat_l; [lra|]. lra.
Qed.

(** A priori bound: [||F^k V0 - Vf|| <= g^k ||V0 - Vf|| <= g^k ||F V0 - V0||/(1-g)]. *)
Theorem a_priori_bound : forall V0 k,
  norm (vsub (iter k F V0) Vf) <= g ^ k * norm (vsub V0 Vf) /\
  g ^ k * norm (vsub V0 Vf) <= g ^ k * norm (vsub (F V0) V0) / (1 - g).
Proof.
  intros V0 k. split.
  - induction k; simpl.
    + lra.
    + eapply Rle_trans; [apply norm_F_fixed|]. rewrite Rmult_assoc.
      apply Rmult_le_compat_l; [lra | exact IHk].
  - unfold Rdiv. rewrite Rmult_assoc. apply Rmult_le_compat_l; [apply pow_le; lra|].
    apply residual_bound.
Qed.
End ContractionBounds.
End Abstract.
End Vectors.
