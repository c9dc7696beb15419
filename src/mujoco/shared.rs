//! A value that borrows a [`Model`] kept together with a shared handle to that model, so that
//! the model lives exactly as long as something built on it does, and no longer.
//!
//! [`Data`](super::Data), and every simulation or renderer built on one, borrows its model
//! (`Data<'m>` cannot outlive `&'m Model`). A long-lived owner that cannot name a lifetime, such
//! as a Python object, would otherwise have to leak the model. [`WithModel`] holds the value
//! and an `Arc<Model>` side by side and hands the value out only inside a closure that works
//! for every lifetime, so no reference into the model escapes it.

use std::sync::Arc;

use super::Model;

/// Names, for each lifetime `'m`, the type of a value that borrows a model for `'m`: for
/// example `type Of<'m> = Data<'m>`.
pub trait BorrowsModel {
    /// The value, borrowing its model for `'m`.
    type Of<'m>;
}

/// A value of `B::Of` and the model it borrows, dropped in that order.
pub struct WithModel<B: BorrowsModel> {
    // Fields drop in declaration order: the value before the model it borrows.
    value: B::Of<'static>,
    model: Arc<Model>,
}

impl<B: BorrowsModel> WithModel<B> {
    /// The value `build` makes from `model`, kept with it.
    pub fn try_new<E>(
        model: Arc<Model>,
        build: impl for<'m> FnOnce(&'m Model) -> Result<B::Of<'m>, E>,
    ) -> Result<WithModel<B>, E> {
        // SAFETY: the model sits on the heap behind the Arc, which `Self` keeps and drops only
        // after the value (field order); moving `Self` moves the Arc, not the model, so the
        // reference stays valid for as long as the value exists. The 'static is never handed
        // out: `with` and `with_mut` shorten it to a lifetime the caller cannot name.
        let m: &'static Model = unsafe { &*Arc::as_ptr(&model) };
        let value = build(m)?;
        Ok(WithModel { value, model })
    }

    /// The model the value borrows.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// `f` of the model and the value.
    pub fn with<R>(&self, f: impl for<'m> FnOnce(&'m Model, &'m B::Of<'m>) -> R) -> R {
        let v: *const B::Of<'static> = &self.value;
        // SAFETY: `B::Of<'static>` and `B::Of<'_>` differ only in a lifetime, so they have the
        // same layout. The value's references point into `self.model`, valid for this borrow
        // of `self`. `f` holds for every lifetime, so it can neither keep a reference past the
        // call (R is chosen outside the binder) nor store into the value one that lives shorter
        // than the model.
        // The cast changes only the lifetime, which clippy does not see.
        #[allow(clippy::unnecessary_cast)]
        let v: &B::Of<'_> = unsafe { &*(v as *const B::Of<'_>) };
        f(&self.model, v)
    }

    /// `f` of the model and the value, mutable.
    pub fn with_mut<R>(&mut self, f: impl for<'m> FnOnce(&'m Model, &'m mut B::Of<'m>) -> R) -> R {
        let v: *mut B::Of<'static> = &mut self.value;
        // SAFETY: as in `with`; the exclusive borrow of `self` makes this the only access.
        #[allow(clippy::unnecessary_cast)]
        let v: &mut B::Of<'_> = unsafe { &mut *(v as *mut B::Of<'_>) };
        f(&self.model, v)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Weak;

    use super::*;
    use crate::mujoco::Data;

    struct DataOf;
    impl BorrowsModel for DataOf {
        type Of<'m> = Data<'m>;
    }

    const XML: &str =
        r#"<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>"#;

    #[test]
    fn the_model_lives_as_long_as_the_value_and_no_longer() {
        let model = Arc::new(Model::from_xml_str(XML).expect("a valid model"));
        let weak: Weak<Model> = Arc::downgrade(&model);
        let mut sim = WithModel::<DataOf>::try_new(model, |m| Data::new(m)).expect("data");
        assert!(weak.upgrade().is_some(), "the value holds its model");
        // One second of free fall moves the ball by g/2 within the integrator's error.
        let dz = sim.with_mut(|_, d| {
            let z0 = d.qpos()[2];
            for _ in 0..500 {
                d.step().expect("a step");
            }
            d.qpos()[2] - z0
        });
        let ts = sim.with(|m, _| m.timestep());
        let t = 500.0 * ts;
        assert!(
            (dz + 0.5 * 9.81 * t * t).abs() < 0.02 * t,
            "fell {dz} m in {t} s"
        );
        drop(sim);
        assert!(
            weak.upgrade().is_none(),
            "the model is freed with its value"
        );
    }
}
