//! `export_fmus!`: the C functions of FMI 2.0 and FMI 3.0, expanded in the user's `cdylib`
//! crate over the models it lists. The core itself defines no symbol, so any number of crates
//! can build on it, and one library can serve several models: fmi2Instantiate and
//! fmi3Instantiate* pick the model by its token, and every other function reads the model from
//! its handle's tag and calls the code compiled for that model (`Instance<M>`), once per call.

/// Expand every `fmi2*` and `fmi3*` function of a shared library serving the listed models,
/// and `pub static MODELS`, their facts in the same order (what a packager reads).
///
/// ```ignore
/// fmu_core::export_fmus!(my_models::BouncingBall, my_models::VanDerPol);
/// ```
///
/// Each model implements [`Model`](crate::model::Model). Debug builds also export two test
/// hooks, `fmu_core_caught_panics` (the number of panics caught at the C boundary) and
/// `fmu_core_panic_for_test` (panics inside the guard of an instance).
#[macro_export]
macro_rules! export_fmus {
    ($($model:ty),+ $(,)?) => {
        /// The facts of every model this library exports, in the order of `export_fmus!`.
        pub static MODELS: &[&'static $crate::model::ModelInfo] = &[$(<$model as $crate::model::Model>::INFO),+];
        $crate::__fmi2_exports!([$($model),+]);
        $crate::__fmi3_exports!([$($model),+]);
        $crate::__test_hooks!([$($model),+]);
    };
}

/// The instantiation table of the listed models.
#[doc(hidden)]
#[macro_export]
macro_rules! __entries {
    ([$($model:ty),+]) => {
        &[$($crate::skin::Entry::of::<$model>()),+]
    };
}

/// `$body` with `$alias` the model whose instance `$c` is, or `$otherwise` for NULL and a
/// pointer of no listed model: one load of the tag and a compare per model before it.
#[doc(hidden)]
#[macro_export]
macro_rules! __dispatch {
    ($c:expr, [$($model:ty),+], $alias:ident => $body:expr, $otherwise:expr) => {{
        // SAFETY: the FMI argument rules (see `fmu_core::skin`): a component is NULL or a
        // handle this library made.
        let tag = unsafe { $crate::handle::tag_of($c) };
        $(if tag == <$crate::instance::Instance<$model> as $crate::handle::Tagged>::TAG {
            type $alias = $model;
            $body
        } else)+ {
            $otherwise
        }
    }};
}

/// The functions of one version that take a component first and return a status.
#[doc(hidden)]
#[macro_export]
macro_rules! __exports {
    ($f:ident, $models:tt; $($name:ident($c:ident: $cty:ty $(, $arg:ident: $ty:ty)*);)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name($c: $cty $(, $arg: $ty)*) -> ::std::ffi::c_int {
            $crate::__dispatch!($c, $models, __Model => unsafe { $f::$name::<__Model>($c $(, $arg)*) }, $crate::skin::refused())
        }
    )*};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __test_hooks {
    ($models:tt) => {
        const _: () = {
            /// Test hook (not an FMI function; debug builds only): the number of panics caught
            /// at the C boundary. A panic is a bug even when it is caught, and an instance
            /// without a logger cannot report one, so the tests read this count.
            #[cfg(debug_assertions)]
            #[unsafe(no_mangle)]
            pub extern "C" fn fmu_core_caught_panics() -> u64 {
                $crate::skin::caught_panics()
            }

            /// Test hook (debug builds only): panics inside the guard every FMI function runs
            /// in, so that the tests can see a panic caught, reported and the instance poisoned.
            #[cfg(debug_assertions)]
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmu_core_panic_for_test(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
                $crate::__dispatch!(c, $models, __Model => unsafe { $crate::skin::panic_for_test::<__Model>(c) }, $crate::skin::refused())
            }
        };
    };
}
