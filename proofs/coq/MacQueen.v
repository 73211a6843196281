(** * MacQueen: MacQueen's bounds and the crate's certificate (proofs/macqueen_bounds.md)

    This file states the bounds exactly as [src/plan/certificate.rs] ([certify_with_prior],
    [lowest_index_policy]) and [src/plan/value_iteration.rs] (the Jacobi loop) compute them, in
    exact real arithmetic.  With [D = T v - v] and [c = g/(1-g)]:
      lower(s) = T v(s) + c * min D - slack,     upper(s) = T v(s) + c * max D + slack,
      policy_loss_bound = fold max 0 over s of (upper(s) - lower(s))   (before intersecting),
      bound             = fold max 0 over s of max(upper(s) - v(s), v(s) - lower(s))
    (after intersecting with optional prior bounds: lower := max(lower, prior_lower),
     upper := min(upper, prior_upper)).
    [slack] is any non-negative number.  In the crate it is [rounding_slack/(1-g)], the
    allowance for floating-point rounding; that the float computation stays within it is the
    floating-point part of proofs/macqueen_bounds.md item 5, which is NOT proved here (the
    theorems below cover the exact-arithmetic inequalities; the slack only weakens them). *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman.
Open Scope R_scope.

(** ** Generic facts about brackets *)
Section Brackets.
Variable N : nat.

Lemma vmin_ext : forall X Y, veq N X Y -> vmin N X = vmin N Y.
Proof. intros X Y H. unfold vmin, bmin. f_equal. apply bmax_ext. intros i Hi. rewrite H; auto. Qed.

Lemma vmax_ext : forall X Y, veq N X Y -> vmax N X = vmax N Y.
Proof. intros X Y H. unfold vmax. apply bmax_ext. auto. Qed.

(** The crate's [bound] (a fold of [max] starting from 0). *)
Definition cert_bound (v L U : vec) : R := Rmax 0 (bmax N (fun s => Rmax (U s - v s) (v s - L s))).
(** The crate's [policy_loss_bound] (a fold of [max] starting from 0). *)
Definition cert_policy_loss_bound (L U : vec) : R := Rmax 0 (bmax N (fun s => U s - L s)).
(** Intersection with prior bounds. *)
Definition meet_lower (L L' : vec) : vec := fun s => Rmax (L s) (L' s).
Definition meet_upper (U U' : vec) : vec := fun s => Rmin (U s) (U' s).

Lemma cert_bound_sound : forall v X L U,
  (forall s, (s <= N)%nat -> L s <= X s <= U s) -> norm N (vsub v X) <= cert_bound v L U.
Proof.
  intros v X L U H. apply norm_le. intros s Hs. unfold vsub. specialize (H s Hs).
  eapply Rle_trans; [| apply Rmax_r].
  eapply Rle_trans; [| apply (bmax_ge N (fun s => Rmax (U s - v s) (v s - L s)) s Hs)].
  simpl. unfold Rabs. destruct (Rcase_abs (v s - X s)).
  - eapply Rle_trans; [| apply Rmax_l]. lra.
  - eapply Rle_trans; [| apply Rmax_r]. lra.
Qed.

Lemma cert_policy_loss_bound_sound : forall X Y L U,
  (forall s, (s <= N)%nat -> L s <= Y s /\ Y s <= X s /\ X s <= U s) ->
  norm N (vsub X Y) <= cert_policy_loss_bound L U.
Proof.
  intros X Y L U H. apply norm_le. intros s Hs. unfold vsub. specialize (H s Hs).
  eapply Rle_trans; [| apply Rmax_r].
  eapply Rle_trans; [| apply (bmax_ge N (fun s => U s - L s) s Hs)].
  rewrite Rabs_right; lra.
Qed.

Lemma meet_sound : forall X L U L' U',
  (forall s, (s <= N)%nat -> L s <= X s <= U s) ->
  (forall s, (s <= N)%nat -> L' s <= X s <= U' s) ->
  forall s, (s <= N)%nat -> meet_lower L L' s <= X s <= meet_upper U U' s.
Proof.
  intros X L U L' U' H H' s Hs. specialize (H s Hs). specialize (H' s Hs).
  unfold meet_lower, meet_upper. split; [apply Rmax_lub | apply Rmin_glb]; lra.
Qed.
End Brackets.

Section Certificate.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable r : nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.

Local Notation T := (T N A P r g).
Local Notation Td := (Td N P r g).
Local Notation greedy := (greedy N A P r g).

(** [V*], the (unique) fixed point of T. *)
Variable Vstar : vec.
Hypothesis Vstar_fixed : fixed_point N T Vstar.

(** [D = T v - v], the change of one sweep. *)
Definition delta (v : vec) : vec := vsub (T v) v.
(** [certify]'s per-state bounds before intersection; [slack] = the rounding allowance. *)
Definition cert_lower (v : vec) (slack : R) : vec := fun s => T v s + g / (1 - g) * vmin N (delta v) - slack.
Definition cert_upper (v : vec) (slack : R) : vec := fun s => T v s + g / (1 - g) * vmax N (delta v) + slack.

Lemma Td_mono : forall d, det_policy N A d -> monotone N (Td d).
Proof. intros. apply (Td_monotone N A P r g); auto. Qed.
Lemma Td_sh : forall d, det_policy N A d -> shift_equivariant N g (Td d).
Proof. intros. apply (Td_shift N A P r g); auto. Qed.

(** ** MacQueen's bounds (item 1): [T v + c min D <= V^(pi_v) <= V* <= T v + c max D] for the
    greedy policy [pi_v] of [v], whatever [v]. *)
Theorem macqueen_bounds : forall v d Vd, greedy v d -> fixed_point N (Td d) Vd ->
  forall s, (s <= N)%nat ->
    T v s + g / (1 - g) * vmin N (delta v) <= Vd s /\
    Vd s <= Vstar s /\
    Vstar s <= T v s + g / (1 - g) * vmax N (delta v).
Proof.
  intros v d Vd [Hd Hg] HVd s Hs. split; [| split].
  - pose proof (macqueen_lower_abstract N g g_range (Td d) (Td_mono d Hd) (Td_sh d Hd) Vd HVd v s Hs).
    rewrite (Hg s Hs) in H.
    rewrite (vmin_ext N (vsub (Td d v) v) (delta v)) in H; auto.
    intros i Hi. unfold vsub, delta. rewrite (Hg i Hi). reflexivity.
  - eapply (Vd_le_Vstar N A P r g); eauto.
  - apply (macqueen_upper_abstract N g g_range T) with (Vf := Vstar); auto.
    + apply (T_monotone N A P r g); auto.
    + apply (T_shift N A P r g); auto.
Qed.

(** The weaker form [v + min D/(1-g) <= V* <= v + max D/(1-g)]. *)
Theorem macqueen_weak_bounds : forall v s, (s <= N)%nat ->
  v s + vmin N (delta v) / (1 - g) <= Vstar s /\ Vstar s <= v s + vmax N (delta v) / (1 - g).
Proof.
  intros v s Hs. apply (residual_componentwise N g g_range T); auto.
  - apply (T_monotone N A P r g); auto.
  - apply (T_shift N A P r g); auto.
Qed.

(** ** [certify] (no prior bounds, item 5 in exact arithmetic): for every slack >= 0,
    [lower <= V^policy <= V* <= upper], [||v - V*|| <= bound] and
    [||V* - V^policy|| <= policy_loss_bound], where [policy] is the greedy policy of [v]
    (the crate's lowest-index one, [greedy_lowest], or any other greedy tie-break). *)
Theorem certify_sound : forall v slack d Vd, 0 <= slack -> greedy v d -> fixed_point N (Td d) Vd ->
  (forall s, (s <= N)%nat -> cert_lower v slack s <= Vd s /\ Vd s <= Vstar s /\ Vstar s <= cert_upper v slack s) /\
  norm N (vsub v Vstar) <= cert_bound N v (cert_lower v slack) (cert_upper v slack) /\
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower v slack) (cert_upper v slack).
Proof.
  intros v slack d Vd Hsl Hg HVd.
  assert (H : forall s, (s <= N)%nat ->
     cert_lower v slack s <= Vd s /\ Vd s <= Vstar s /\ Vstar s <= cert_upper v slack s).
  { intros s Hs. destruct (macqueen_bounds v d Vd Hg HVd s Hs) as [H1 [H2 H3]].
    unfold cert_lower, cert_upper. repeat split; lra. }
  split; [exact H | split].
  - apply cert_bound_sound. intros s Hs. destruct (H s Hs) as [H1 [H2 H3]]. split; lra.
  - apply cert_policy_loss_bound_sound. intros s Hs. destruct (H s Hs) as [H1 [H2 H3]]. auto.
Qed.

(** [certify] with the crate's greedy policy (lowest maximising action). *)
Corollary certify_sound_lowest_index : forall v slack Vd, 0 <= slack ->
  fixed_point N (Td (greedy_lowest N A P r g v)) Vd ->
  norm N (vsub v Vstar) <= cert_bound N v (cert_lower v slack) (cert_upper v slack) /\
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower v slack) (cert_upper v slack).
Proof.
  intros v slack Vd Hsl HVd.
  destruct (certify_sound v slack _ Vd Hsl (greedy_lowest_is_greedy N A P r g v) HVd) as [_ H]. exact H.
Qed.

(** Width of the bracket: [policy_loss_bound = c * sp(D) + 2 slack] (so, with no rounding,
    [0 <= V* - V^(pi_v) <= c sp(D)]). *)
Theorem cert_width : forall v slack, 0 <= slack ->
  cert_policy_loss_bound N (cert_lower v slack) (cert_upper v slack) = g / (1 - g) * span N (delta v) + 2 * slack.
Proof.
  intros v slack Hsl. unfold cert_policy_loss_bound, cert_lower, cert_upper.
  rewrite (bmax_ext N _ (fun _ => g / (1 - g) * span N (delta v) + 2 * slack))
    by (intros; unfold span; ring).
  rewrite bmax_const. apply Rmax_right.
  assert (0 <= g / (1 - g)) by (apply c_nonneg; lra).
  assert (0 <= span N (delta v)) by (unfold span, vmax, vmin; pose proof (bmin_le_bmax N (delta v)); lra).
  nra.
Qed.

(** ** [certify_with_prior]: intersecting with any valid prior bounds keeps every claim;
    [policy_loss_bound] is taken from the bracket before intersecting (as the code does). *)
Theorem certify_with_prior_sound : forall v slack d Vd (pl pu : vec),
  0 <= slack -> greedy v d -> fixed_point N (Td d) Vd ->
  (forall s, (s <= N)%nat -> pl s <= Vstar s <= pu s) ->
  (forall s, (s <= N)%nat ->
     meet_lower (cert_lower v slack) pl s <= Vstar s <= meet_upper (cert_upper v slack) pu s) /\
  norm N (vsub v Vstar) <= cert_bound N v (meet_lower (cert_lower v slack) pl) (meet_upper (cert_upper v slack) pu) /\
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower v slack) (cert_upper v slack).
Proof.
  intros v slack d Vd pl pu Hsl Hg HVd Hp.
  destruct (certify_sound v slack d Vd Hsl Hg HVd) as [H [_ Hloss]].
  assert (Hm : forall s, (s <= N)%nat ->
     meet_lower (cert_lower v slack) pl s <= Vstar s <= meet_upper (cert_upper v slack) pu s).
  { apply meet_sound; auto. intros s Hs. destruct (H s Hs) as [H1 [H2 H3]]. split; lra. }
  split; [exact Hm | split; [apply cert_bound_sound; exact Hm | exact Hloss]].
Qed.

(** ** The Jacobi value-iteration loop's final certificate ([ValueIteration::jacobi]):
    after the last sweep [v = T w], the bounds of that sweep (at [w], slack [s1]) are the prior
    of [certify_with_prior] at the returned vector [v'] ([v] itself under the sup-norm rule, the
    midpoint under the span rule: any vector), slack [s2].  The returned bound is sound. *)
Theorem vi_returned_bound_sound : forall w v' s1 s2 d Vd,
  0 <= s1 -> 0 <= s2 -> greedy v' d -> fixed_point N (Td d) Vd ->
  norm N (vsub v' Vstar) <=
    cert_bound N v' (meet_lower (cert_lower v' s2) (cert_lower w s1)) (meet_upper (cert_upper v' s2) (cert_upper w s1)) /\
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower v' s2) (cert_upper v' s2).
Proof.
  intros w v' s1 s2 d Vd H1 H2 Hg HVd.
  destruct (T_fixed_point_exists N A P r g g_range P_nonneg P_row_sum) as [_ _].
  pose proof (greedy_lowest_is_greedy N A P r g w) as Hgw.
  destruct (Td_fixed_point_exists N A P r g g_range P_nonneg P_row_sum (greedy_lowest N A P r g w) (proj1 Hgw))
    as [Vw HVw].
  destruct (certify_sound w s1 _ Vw H1 Hgw HVw) as [Hw _].
  destruct (certify_with_prior_sound v' s2 d Vd (cert_lower w s1) (cert_upper w s1) H2 Hg HVd) as [_ [Hb Hl]].
  - intros s Hs. destruct (Hw s Hs) as [Ha [Hb Hc]]. split; lra.
  - split; auto.
Qed.

(** ** The midpoint and the span rule (items 1 and 3): the midpoint
    [M = T v + c (max D + min D)/2] satisfies [||M - V*|| <= c sp(D)/2]; hence the Jacobi loop's
    in-loop bound under the span rule, [slack + c sp(D)/2], bounds the error of the returned
    midpoint, and the loop's test [bound <= eps] gives [||M - V*|| <= eps]. *)
Definition midpoint (v : vec) : vec := fun s => T v s + g / (1 - g) * (vmax N (delta v) + vmin N (delta v)) / 2.

Theorem midpoint_error : forall v, norm N (vsub (midpoint v) Vstar) <= g / (1 - g) * span N (delta v) / 2.
Proof.
  intros v. apply norm_le. intros s Hs.
  pose proof (T_fixed_point_exists N A P r g g_range P_nonneg P_row_sum) as _.
  pose proof (greedy_lowest_is_greedy N A P r g v) as Hg.
  destruct (Td_fixed_point_exists N A P r g g_range P_nonneg P_row_sum _ (proj1 Hg)) as [Vd HVd].
  destruct (macqueen_bounds v _ Vd Hg HVd s Hs) as [H1 [H2 H3]].
  unfold vsub, midpoint, span. apply Rabs_le. split; lra.
Qed.

Theorem span_rule_sound : forall v slack eps, 0 <= slack ->
  slack + g / (1 - g) * span N (delta v) / 2 <= eps -> norm N (vsub (midpoint v) Vstar) <= eps.
Proof. intros v slack eps Hs He. pose proof (midpoint_error v). lra. Qed.

(** The sup-norm rule's in-loop bound: [||T w - V*|| <= slack + c ||T w - w||]. *)
Theorem sup_norm_rule_sound : forall w slack eps, 0 <= slack ->
  slack + g / (1 - g) * norm N (delta w) <= eps -> norm N (vsub (T w) Vstar) <= eps.
Proof.
  intros w slack eps Hs He.
  pose proof (a_posteriori_bound N g g_range T (T_contraction N A P r g g_range P_nonneg P_row_sum) Vstar Vstar_fixed w).
  unfold delta in He. lra.
Qed.

(** Item 4: the span rule's statistic is at most the sup-norm rule's, so on the same iterates
    (same slack) the span rule fires no later. *)
Theorem span_rule_no_later : forall v slack,
  slack + g / (1 - g) * span N (delta v) / 2 <= slack + g / (1 - g) * norm N (delta v).
Proof.
  intros v slack. pose proof (span_le_2norm N (delta v)).
  assert (0 <= g / (1 - g)) by (apply c_nonneg; lra). nra.
Qed.

(** ** Near-greedy policies ([lowest_index_policy], proofs/macqueen_bounds.md last section):
    if [T_d v >= T v - eta] (eta >= 0) then [V^d >= lower - eta/(1-g)], so
    [||V* - V^d|| <= policy_loss_bound + eta/(1-g)] (the crate: eta = tau + 2e). *)
Theorem near_greedy_loss : forall v slack d Vd eta, 0 <= slack -> 0 <= eta ->
  det_policy N A d -> fixed_point N (Td d) Vd ->
  (forall s, (s <= N)%nat -> T v s - eta <= Td d v s) ->
  norm N (vsub Vstar Vd) <= cert_policy_loss_bound N (cert_lower v slack) (cert_upper v slack) + eta / (1 - g).
Proof.
  intros v slack d Vd eta Hsl Heta Hd HVd Hnear.
  assert (Hmin : vmin N (delta v) - eta <= vmin N (vsub (Td d v) v)).
  { unfold vmin. apply bmin_ge. intros i Hi. pose proof (bmin_le N (delta v) i Hi).
    unfold delta, vsub in *. specialize (Hnear i Hi). lra. }
  assert (Hlow : forall s, (s <= N)%nat -> cert_lower v slack s - eta / (1 - g) <= Vd s).
  { intros s Hs.
    pose proof (macqueen_lower_abstract N g g_range (Td d) (Td_mono d Hd) (Td_sh d Hd) Vd HVd v s Hs).
    specialize (Hnear s Hs). unfold cert_lower.
    assert (0 <= g / (1 - g)) by (apply c_nonneg; lra).
    replace (eta / (1 - g)) with (eta + g / (1 - g) * eta) by (field; lra).
    nra. }
  assert (Hup : forall s, (s <= N)%nat -> Vstar s <= cert_upper v slack s).
  { intros s Hs. pose proof (greedy_lowest_is_greedy N A P r g v) as Hg.
    destruct (Td_fixed_point_exists N A P r g g_range P_nonneg P_row_sum _ (proj1 Hg)) as [Vg HVg].
    destruct (certify_sound v slack _ Vg Hsl Hg HVg) as [H _]. apply H; auto. }
  assert (Hle : vle N Vd Vstar) by (eapply (Vd_le_Vstar N A P r g); eauto).
  apply norm_le. intros s Hs. unfold vsub. rewrite Rabs_right by (specialize (Hle s Hs); lra).
  eapply Rle_trans; [| apply Rplus_le_compat_r; apply Rmax_r].
  pose proof (bmax_ge N (fun s => cert_upper v slack s - cert_lower v slack s) s Hs). simpl in H.
  specialize (Hlow s Hs). specialize (Hup s Hs). lra.
Qed.
End Certificate.
