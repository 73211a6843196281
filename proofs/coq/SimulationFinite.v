(** * SimulationFinite: the finite-horizon simulation lemma (proofs/simulation_lemma.md item 3)

    Two models (P, r), (Ph, rh), steps t = 1..T without discount, rewards of the first model in
    [0, Rmax], any Markov policy sigma (acting at step T - m when m steps remain).  With
    eps_r >= |r - rh| and eps_P >= ||P(.|s,a) - Ph(.|s,a)||_1:
      ||V_T - Vh_T|| <= T eps_r + eps_P Rmax T (T - 1) / 4,
    hence |J_M(sigma) - J_Mh(sigma)| <= the same for every start distribution. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon SpanContraction Simulation.
Open Scope R_scope.

Section SimFinite.
Variable N : nat.
Variable A : nat -> nat.
Variables P Ph : nat -> nat -> nat -> R.
Variables r rh : nat -> nat -> R.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Hypothesis Ph_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= Ph s a s'.
Hypothesis Ph_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (Ph s a) = 1.
Variable T : nat.
Variable sigma : nat -> nat -> nat -> R.
Hypothesis sigma_pol : mpolicy N A T sigma.
Variables eps_r eps_P Rmax : R.
Hypothesis r_range : forall s a, (s <= N)%nat -> (a <= A s)%nat -> 0 <= r s a <= Rmax.
Hypothesis eps_r_bound : forall s a, (s <= N)%nat -> (a <= A s)%nat -> Rabs (r s a - rh s a) <= eps_r.
Hypothesis eps_P_bound : forall s a, (s <= N)%nat -> (a <= A s)%nat ->
  bsum N (fun x => Rabs (P s a x - Ph s a x)) <= eps_P.

(** Values with m steps to go (sigma acts at step T - m). *)
Fixpoint Vm (Q : nat -> nat -> nat -> R) (rw : nat -> nat -> R) (m : nat) : vec :=
  match m with
  | O => fun _ => 0
  | S m' => fun s => bsum (A s) (fun a => sigma (T - S m')%nat s a * (rw s a + bsum N (fun x => Q s a x * Vm Q rw m' x)))
  end.

Lemma Vm_range : forall m, (m <= T)%nat -> forall s, (s <= N)%nat -> 0 <= Vm P r m s <= INR m * Rmax.
Proof.
  induction m; intros Hm s Hs; simpl Vm; [simpl; lra|].
  destruct (sigma_pol (T - S m)%nat ltac:(lia) s Hs) as [Hp H1].
  assert (Hb : forall a, (a <= A s)%nat -> 0 <= r s a + bsum N (fun x => P s a x * Vm P r m x) <= INR (S m) * Rmax).
  { intros a Ha. destruct (r_range s a Hs Ha) as [R0 R1].
    assert (0 <= bsum N (fun x => P s a x * Vm P r m x) <= INR m * Rmax).
    { split.
      - apply bsum_nonneg. intros x Hx. apply Rmult_le_pos; [apply P_nonneg; auto | apply IHm; auto; lia].
      - rewrite <- (Rmult_1_l (INR m * Rmax)), <- (P_row_sum s a Hs Ha), <- bsum_scal_r.
        apply bsum_le. intros x Hx. apply Rmult_le_compat_l; [apply P_nonneg; auto | apply IHm; auto; lia]. }
    rewrite S_INR. lra. }
  split.
  - apply bsum_nonneg. intros a Ha. apply Rmult_le_pos; [apply Hp; auto | apply Hb; auto].
  - rewrite <- (Rmult_1_l (INR (S m) * Rmax)), <- H1, <- bsum_scal_r.
    apply bsum_le. intros a Ha. apply Rmult_le_compat_l; [apply Hp; auto | apply Hb; auto].
Qed.

Lemma step_bound : forall m, (m < T)%nat -> forall s, (s <= N)%nat ->
  Rabs (Vm P r (S m) s - Vm Ph rh (S m) s) <=
  eps_r + eps_P * (INR m * Rmax) / 2 + norm N (vsub (Vm P r m) (Vm Ph rh m)).
Proof.
  intros m Hm s Hs. simpl Vm. rewrite <- bsum_minus.
  destruct (sigma_pol (T - S m)%nat ltac:(lia) s Hs) as [Hp H1].
  rewrite (bsum_ext (A s) _ (fun a => sigma (T - S m)%nat s a *
             ((r s a - rh s a) + bsum N (fun x => (P s a x - Ph s a x) * Vm P r m x)
              + bsum N (fun x => Ph s a x * (Vm P r m x - Vm Ph rh m x))))).
  2: { intros a Ha.
       rewrite (bsum_ext N (fun x => (P s a x - Ph s a x) * Vm P r m x) (fun x => P s a x * Vm P r m x - Ph s a x * Vm P r m x)) by (intros; ring).
       rewrite (bsum_ext N (fun x => Ph s a x * (Vm P r m x - Vm Ph rh m x)) (fun x => Ph s a x * Vm P r m x - Ph s a x * Vm Ph rh m x)) by (intros; ring).
       rewrite !bsum_minus. ring. }
  apply convex_abs_le; auto. intros a Ha.
  assert (Hsp : span N (Vm P r m) <= INR m * Rmax).
  { unfold span, vmax, vmin.
    assert (bmax N (Vm P r m) <= INR m * Rmax) by (apply bmax_le; intros; apply Vm_range; auto; lia).
    assert (0 <= bmin N (Vm P r m)) by (apply bmin_ge; intros; apply Vm_range; auto; lia). lra. }
  assert (Hsp0 : 0 <= span N (Vm P r m)) by (unfold span, vmax, vmin; pose proof (bmin_le_bmax N (Vm P r m)); lra).
  (* the transition term, by the half-span bound *)
  assert (HT1 : Rabs (bsum N (fun x => (P s a x - Ph s a x) * Vm P r m x)) <= eps_P * (INR m * Rmax) / 2).
  { pose proof (diff_dot_le N (P s a) (Ph s a) (Vm P r m) (P_row_sum s a Hs Ha) (Ph_row_sum s a Hs Ha)) as D1.
    pose proof (diff_dot_le N (Ph s a) (P s a) (Vm P r m) (Ph_row_sum s a Hs Ha) (P_row_sum s a Hs Ha)) as D2.
    rewrite (bsum_ext N (fun x => Rabs (Ph s a x - P s a x)) (fun x => Rabs (P s a x - Ph s a x))) in D2
      by (intros; apply Rabs_minus_sym).
    assert (E : bsum N (fun x => (Ph s a x - P s a x) * Vm P r m x) = - bsum N (fun x => (P s a x - Ph s a x) * Vm P r m x)).
    { rewrite (bsum_ext N _ (fun x => -1 * ((P s a x - Ph s a x) * Vm P r m x))) by (intros; ring).
      rewrite bsum_scal_l. ring. }
    rewrite E in D2. pose proof (eps_P_bound s a Hs Ha) as HeP.
    assert (HL1 : 0 <= bsum N (fun x => Rabs (P s a x - Ph s a x))) by (apply bsum_nonneg; intros; apply Rabs_pos).
    assert (bsum N (fun x => Rabs (P s a x - Ph s a x)) / 2 * span N (Vm P r m) <= eps_P * (INR m * Rmax) / 2).
    { replace (eps_P * (INR m * Rmax) / 2) with (eps_P / 2 * (INR m * Rmax)) by (unfold Rdiv; ring).
      apply Rmult_le_compat; [unfold Rdiv; apply Rmult_le_pos; lra | exact Hsp0 | unfold Rdiv; apply Rmult_le_compat_r; lra | exact Hsp]. }
    apply Rabs_le. split; lra. }
  (* the propagated error *)
  assert (HT2 : Rabs (bsum N (fun x => Ph s a x * (Vm P r m x - Vm Ph rh m x))) <= norm N (vsub (Vm P r m) (Vm Ph rh m))).
  { apply convex_abs_le; [intros x Hx; apply Ph_nonneg; auto | apply Ph_row_sum; auto |].
    intros x Hx. apply (norm_ge N (vsub (Vm P r m) (Vm Ph rh m)) x Hx). }
  pose proof (eps_r_bound s a Hs Ha) as HR.
  eapply Rle_trans; [apply Rabs_triang|]. apply Rplus_le_compat; [| exact HT2].
  eapply Rle_trans; [apply Rabs_triang|]. lra.
Qed.

Lemma sum_first : forall m, ssum m (fun k => INR k) = INR m * (INR m - 1) / 2.
Proof.
  induction m; [simpl; field|].
  change (ssum (S m) (fun k => INR k)) with (ssum m (fun k => INR k) + INR m). rewrite IHm, S_INR. field.
Qed.

Theorem simulation_finite_values : forall m, (m <= T)%nat ->
  norm N (vsub (Vm P r m) (Vm Ph rh m)) <= INR m * eps_r + eps_P * Rmax * (INR m * (INR m - 1)) / 4.
Proof.
  induction m; intros Hm.
  - simpl INR. replace (0 * eps_r + eps_P * Rmax * (0 * (0 - 1)) / 4) with 0 by field.
    apply norm_le. intros s Hs. simpl. unfold vsub. rewrite Rminus_diag_eq, Rabs_R0 by reflexivity. lra.
  - apply norm_le. intros s Hs. change (vsub (Vm P r (S m)) (Vm Ph rh (S m)) s) with (Vm P r (S m) s - Vm Ph rh (S m) s).
    eapply Rle_trans; [apply step_bound; auto; lia|].
    specialize (IHm ltac:(lia)). rewrite S_INR.
    replace ((INR m + 1) * eps_r + eps_P * Rmax * ((INR m + 1) * (INR m + 1 - 1)) / 4)
      with (eps_r + eps_P * (INR m * Rmax) / 2 + (INR m * eps_r + eps_P * Rmax * (INR m * (INR m - 1)) / 4)) by field.
    lra.
Qed.

(** [|J_M(sigma) - J_Mh(sigma)| <= T eps_r + eps_P Rmax T (T-1)/4] for every start distribution. *)
Theorem simulation_finite_horizon : forall rho : vec,
  (forall s, (s <= N)%nat -> 0 <= rho s) -> bsum N rho = 1 ->
  Rabs (bsum N (fun s => rho s * Vm P r T s) - bsum N (fun s => rho s * Vm Ph rh T s))
  <= INR T * eps_r + eps_P * Rmax * (INR T * (INR T - 1)) / 4.
Proof.
  intros rho Hr H1. rewrite <- bsum_minus.
  rewrite (bsum_ext N _ (fun s => rho s * (Vm P r T s - Vm Ph rh T s))) by (intros; ring).
  eapply Rle_trans; [| apply (simulation_finite_values T (le_n T))].
  apply convex_abs_le; auto. intros s Hs. apply (norm_ge N (vsub (Vm P r T) (Vm Ph rh T)) s Hs).
Qed.
End SimFinite.
