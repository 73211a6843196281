//! The [`IrlMethod`](super::IrlMethod) impl of the probabilistic methods, written once: each
//! settings type has an associated `NAME` and a `fit(mdp, expert)` whose outcome carries
//! `reward`, `policy`, `termination` and `iterations`, so the common view only moves those
//! four fields into an [`IrlFit`](super::IrlFit).

/// `impl IrlMethod for $settings` from its `NAME` and its `fit` (module docs).
macro_rules! impl_irl_method {
    ($settings:ty) => {
        impl $crate::irl::IrlMethod for $settings {
            fn name(&self) -> &'static str {
                Self::NAME
            }
            fn fit_expert(
                &self,
                mdp: &$crate::mdp::Mdp,
                expert: $crate::irl::ExpertData<'_>,
            ) -> $crate::error::Result<$crate::irl::IrlFit> {
                let fit = self.fit(mdp, expert)?;
                Ok($crate::irl::IrlFit {
                    method: Self::NAME,
                    reward: fit.reward,
                    policy: fit.policy,
                    termination: fit.termination,
                    iterations: fit.iterations,
                })
            }
        }
    };
}

pub(crate) use impl_irl_method;
