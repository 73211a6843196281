(** * Occupancy: the discounted occupancy measure, its flow and value identities
    (proofs/occupancy_identities.md items 1–2)

    For a stochastic policy pi and a start distribution rho, the unnormalised occupancy is
      x(s') = sum_s rho(s) E_s'(s),   E_s' = the value of pi for the state reward 1[s = s'],
    i.e. x = rho^T (I - g P_pi)^(-1) (column s'), without any matrix inverse.  Then
    (flow) x(s') = rho(s') + g sum_s x(s) P_pi(s,s'), (mass) sum x = 1/(1-g), x >= 0, and
    (value) rho^T V^pi = sum_s x(s) r_pi(s) for every reward r. The normalised d = (1-g) x. *)

From Coq Require Import Reals Lra Lia.
From Apprentice Require Import Prelim Operators Bellman FiniteHorizon.
Open Scope R_scope.

Section Occupancy.
Variable N : nat.
Variable A : nat -> nat.
Variable P : nat -> nat -> nat -> R.
Variable g : R.
Hypothesis g_range : 0 <= g < 1.
Hypothesis P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s'.
Hypothesis P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1.
Variable pi : nat -> nat -> R.
Hypothesis pi_pol : policy N A pi.
Variable rho : vec.

Local Notation Pp := (P_pi A P pi).

(** The policy operator for a reward that depends on the state only. *)
Definition Lf (f : vec) : vec -> vec := Tpi N A P (fun s _ => f s) g pi.

Lemma Lf_form : forall f V s, (s <= N)%nat -> Lf f V s = f s + g * bsum N (fun v => Pp s v * V v).
Proof.
  intros f V s Hs. unfold Lf. rewrite Tpi_matrix_form. f_equal.
  unfold r_pi. destruct (pi_pol s Hs) as [_ H1]. rewrite bsum_scal_r, H1. ring.
Qed.

Lemma Lf_contraction : forall f, contraction N g (Lf f).
Proof. intros f. exact (Tpi_contraction N A P (fun s _ => f s) g g_range P_nonneg P_row_sum pi pi_pol). Qed.

(** The value of pi for the state reward f (the fixed point given by Banach's theorem). *)
Definition evalf (f : vec) : vec := proj1_sig (fixed_point_exists N g g_range (Lf f) (Lf_contraction f) (fun _ => 0)).

Lemma evalf_fixed : forall f, fixed_point N (Lf f) (evalf f).
Proof.
  intros f. unfold evalf.
  exact (proj1 (proj2_sig (fixed_point_exists N g g_range (Lf f) (Lf_contraction f) (fun _ => 0)))).
Qed.

Lemma evalf_eq : forall f s, (s <= N)%nat -> evalf f s = f s + g * bsum N (fun v => Pp s v * evalf f v).
Proof. intros f s Hs. rewrite <- (Lf_form f (evalf f) s Hs). symmetry. apply evalf_fixed; auto. Qed.

(** Any fixed point of [Lf f] is [evalf f]. *)
Lemma evalf_unique : forall f W, (forall s, (s <= N)%nat -> W s = f s + g * bsum N (fun v => Pp s v * W v)) ->
  veq N W (evalf f).
Proof.
  intros f W HW. apply (fixed_point_unique N g g_range (Lf f) (Lf_contraction f)).
  - intros s Hs. rewrite Lf_form by auto. symmetry. apply HW; auto.
  - apply evalf_fixed.
Qed.

Definition E (s' : nat) : vec := evalf (fun u => ind s' u).
(** The (unnormalised) discounted occupancy. *)
Definition occ (s' : nat) : R := bsum N (fun s => rho s * E s' s).

Lemma bsum_ind_sym : forall k u (f : nat -> R), (u <= k)%nat -> bsum k (fun s => f s * ind s u) = f u.
Proof.
  intros k u f Hu. rewrite <- (bsum_ind k u f Hu). apply bsum_ext. intros s Hs. unfold ind.
  destruct (Nat.eqb_spec u s), (Nat.eqb_spec s u); subst; try lia; ring.
Qed.

(** ** Flow: [x(s') = rho(s') + g sum_s x(s) P_pi(s,s')]. *)
Theorem occupancy_flow : forall s', (s' <= N)%nat ->
  occ s' = rho s' + g * bsum N (fun s => occ s * Pp s s').
Proof.
  intros s' Hs'.
  (* U(u) = sum_s P_pi(s,s') E_s(u) and Y(u) = (P_pi E_s')(u) solve the same equation *)
  set (U := fun u => bsum N (fun s => Pp s s' * E s u)).
  set (Y := fun u => bsum N (fun v => Pp u v * E s' v)).
  assert (HU : forall u, (u <= N)%nat -> U u = Pp u s' + g * bsum N (fun v => Pp u v * U v)).
  { intros u Hu. unfold U.
    rewrite (bsum_ext N _ (fun s => Pp s s' * ind s u + g * (Pp s s' * bsum N (fun v => Pp u v * E s v)))).
    - rewrite bsum_plus, bsum_ind_sym by auto. rewrite bsum_scal_l. f_equal. f_equal. cbv beta.
      rewrite (bsum_ext N (fun s => Pp s s' * bsum N (fun v => Pp u v * E s v))
                 (fun s => bsum N (fun v => Pp s s' * (Pp u v * E s v)))) by (intros; rewrite <- bsum_scal_l; reflexivity).
      rewrite bsum_swap. apply bsum_ext. intros v Hv. rewrite <- bsum_scal_l. apply bsum_ext. intros; ring.
    - intros s Hs. unfold E. rewrite evalf_eq by auto. cbv beta. ring. }
  assert (HY : forall u, (u <= N)%nat -> Y u = Pp u s' + g * bsum N (fun v => Pp u v * Y v)).
  { intros u Hu. unfold Y.
    rewrite (bsum_ext N _ (fun v => Pp u v * ind s' v + g * (Pp u v * bsum N (fun w => Pp v w * E s' w)))).
    - rewrite bsum_plus, bsum_scal_l.
      rewrite (bsum_ext N (fun v => Pp u v * ind s' v) (fun v => ind s' v * Pp u v)) by (intros; ring).
      rewrite bsum_ind by auto. reflexivity.
    - intros v Hv. unfold E. rewrite evalf_eq by auto. cbv beta. ring. }
  assert (HUY : veq N U Y).
  { intros u Hu. rewrite (evalf_unique (fun u => Pp u s') U HU u Hu), (evalf_unique (fun u => Pp u s') Y HY u Hu).
    reflexivity. }
  (* x(s') = rho(s') + g rho.(P_pi E_s') = rho(s') + g rho.U = rho(s') + g sum_s x(s) P_pi(s,s') *)
  unfold occ at 1.
  rewrite (bsum_ext N _ (fun s => rho s * ind s' s + g * (rho s * Y s))).
  - rewrite bsum_plus, bsum_scal_l.
    rewrite (bsum_ext N (fun s => rho s * ind s' s) (fun s => ind s' s * rho s)) by (intros; ring).
    rewrite bsum_ind by auto. f_equal. f_equal.
    rewrite (bsum_ext N (fun s => rho s * Y s) (fun s => rho s * U s)) by (intros; rewrite HUY; auto).
    unfold U, occ.
    rewrite (bsum_ext N (fun s => rho s * bsum N (fun s0 => Pp s0 s' * E s0 s))
               (fun s => bsum N (fun s0 => rho s * E s0 s * Pp s0 s'))) by (intros; rewrite <- bsum_scal_l; apply bsum_ext; intros; ring).
    rewrite bsum_swap. apply bsum_ext. intros s0 Hs0. rewrite <- bsum_scal_r. reflexivity.
  - intros s Hs. unfold Y, E. rewrite evalf_eq by auto. cbv beta. ring.
Qed.

(** ** Value: [rho^T V^pi = sum_s x(s) r_pi(s)] for every reward r. *)
Theorem occupancy_value : forall (r : nat -> nat -> R) Vpi, fixed_point N (Tpi N A P r g pi) Vpi ->
  bsum N (fun s => rho s * Vpi s) = bsum N (fun s' => occ s' * r_pi A r pi s').
Proof.
  intros r Vpi HV.
  set (W := fun u => bsum N (fun s' => r_pi A r pi s' * E s' u)).
  assert (HW : forall u, (u <= N)%nat -> W u = r_pi A r pi u + g * bsum N (fun v => Pp u v * W v)).
  { intros u Hu. unfold W.
    rewrite (bsum_ext N _ (fun s' => r_pi A r pi s' * ind s' u + g * (r_pi A r pi s' * bsum N (fun v => Pp u v * E s' v)))).
    - rewrite bsum_plus, bsum_ind_sym by auto. rewrite bsum_scal_l. f_equal. f_equal. cbv beta.
      rewrite (bsum_ext N (fun s' => r_pi A r pi s' * bsum N (fun v => Pp u v * E s' v))
                 (fun s' => bsum N (fun v => r_pi A r pi s' * (Pp u v * E s' v)))) by (intros; rewrite <- bsum_scal_l; reflexivity).
      rewrite bsum_swap. apply bsum_ext. intros v Hv. rewrite <- bsum_scal_l. apply bsum_ext. intros; ring.
    - intros s' Hs'. unfold E. rewrite evalf_eq by auto. cbv beta. ring. }
  assert (HWV : veq N W Vpi).
  { apply (fixed_point_unique N g g_range (Tpi N A P r g pi)
             (Tpi_contraction N A P r g g_range P_nonneg P_row_sum pi pi_pol)); auto.
    intros u Hu. rewrite Tpi_matrix_form. symmetry. apply HW; auto. }
  rewrite (bsum_ext N (fun s => rho s * Vpi s) (fun s => rho s * W s)) by (intros; rewrite HWV; auto).
  unfold W, occ.
  rewrite (bsum_ext N (fun s => rho s * bsum N (fun s' => r_pi A r pi s' * E s' s))
             (fun s => bsum N (fun s' => rho s * E s' s * r_pi A r pi s'))) by (intros; rewrite <- bsum_scal_l; apply bsum_ext; intros; ring).
  rewrite bsum_swap. apply bsum_ext. intros s' Hs'. rewrite <- bsum_scal_r. reflexivity.
Qed.

(** ** Mass and sign: [sum_s x(s) = 1/(1-g)] (for a distribution rho) and [x >= 0]. *)
Hypothesis rho_nonneg : forall s, (s <= N)%nat -> 0 <= rho s.
Hypothesis rho_sum : bsum N rho = 1.

Theorem occupancy_mass : bsum N occ = 1 / (1 - g).
Proof.
  set (one := fun (_ : nat) (_ : nat) => 1).
  set (c := fun (_ : nat) => 1 / (1 - g)).
  assert (Hc : fixed_point N (Tpi N A P one g pi) c).
  { intros s Hs. rewrite Tpi_matrix_form. unfold r_pi, one, c. destruct (pi_pol s Hs) as [_ H1].
    rewrite bsum_scal_r, H1, bsum_scal_r.
    destruct (P_pi_stochastic N A P P_nonneg P_row_sum pi pi_pol s Hs) as [_ H2]. rewrite H2. field. lra. }
  pose proof (occupancy_value one c Hc) as H.
  rewrite (bsum_ext N (fun s' => occ s' * r_pi A one pi s') occ) in H.
  - rewrite <- H. unfold c. rewrite bsum_scal_r, rho_sum. ring.
  - intros s' Hs'. unfold r_pi, one. destruct (pi_pol s' Hs') as [_ H1]. rewrite bsum_scal_r, H1. ring.
Qed.

Theorem occupancy_nonneg : forall s', (s' <= N)%nat -> 0 <= occ s'.
Proof.
  intros s' Hs'. unfold occ. apply bsum_nonneg. intros s Hs. apply Rmult_le_pos; [auto|].
  (* E_s' >= 0: the zero vector is a subsolution of L_(ind s') *)
  assert (H0 : vle N (fun _ => 0) (E s')).
  { unfold E. apply (subsolution_le_fixed_point N g g_range (Lf (fun u => ind s' u))).
    - apply (Tpi_monotone N A P (fun s _ => ind s' s) g g_range P_nonneg pi pi_pol).
    - apply (Tpi_shift N A P (fun s _ => ind s' s) g P_row_sum pi pi_pol).
    - apply evalf_fixed.
    - intros u Hu. rewrite Lf_form by auto. rewrite bsum_ext with (g := fun _ => 0) by (intros; ring).
      rewrite bsum_zero. pose proof (ind_range s' u). lra. }
  apply H0; auto.
Qed.
End Occupancy.

(** ** The performance difference lemma in occupancy form (proofs/performance_difference.md):
    [J(pi') - J(pi) = sum_s x^pi'(s) sum_a pi'(a|s) A^pi(s,a)], x^pi' the occupancy of pi'.
    (It holds with any vector in place of V^pi, A^pi(s,a) = Q_V(s,a) - V(s); with V = V^pi,
    rho^T V = J(pi), it is the lemma.) *)
From Apprentice Require Import PerformanceDifference.

Theorem performance_difference_occupancy :
  forall N A P r g (g_range : 0 <= g < 1)
    (P_nonneg : forall s a s', (s <= N)%nat -> (a <= A s)%nat -> (s' <= N)%nat -> 0 <= P s a s')
    (P_row_sum : forall s a, (s <= N)%nat -> (a <= A s)%nat -> bsum N (P s a) = 1)
    pi' (pi'_pol : policy N A pi') (rho Vpi Vpi' : vec),
  fixed_point N (Tpi N A P r g pi') Vpi' ->
  bsum N (fun s => rho s * Vpi' s) - bsum N (fun s => rho s * Vpi s) =
  bsum N (fun s => occ N A P g g_range P_nonneg P_row_sum pi' pi'_pol rho s *
                   bsum (A s) (fun a => pi' s a * adv N P r g Vpi s a)).
Proof.
  intros N A P r g g_range P_nonneg P_row_sum pi' pi'_pol rho Vpi Vpi' HV'.
  pose proof (pdl_fixed_point N A P r g pi' pi'_pol Vpi Vpi' HV') as Hf.
  pose proof (occupancy_value N A P g g_range P_nonneg P_row_sum pi' pi'_pol rho (adv N P r g Vpi) _ Hf) as H.
  rewrite <- bsum_minus. rewrite (bsum_ext N (fun s => rho s * Vpi' s - rho s * Vpi s) (fun s => rho s * vsub Vpi' Vpi s))
    by (intros; unfold vsub; ring).
  rewrite H. reflexivity.
Qed.
