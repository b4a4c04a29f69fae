//! The vector width of the hot loops (Bellman evaluations, banded LU, occupancy propagation),
//! chosen at run time: the same source compiled for AVX-512, AVX2 or the portable baseline.
//!
//! Results do not depend on the choice: Rust never reassociates or fuses floating-point
//! operations, so a loop the compiler vectorises over 8 lanes computes every element with the
//! same operations in the same order as over 2. Only speed changes (a test compares them).

/// Instruction sets a [`multiversion!`] function may run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    /// The target's baseline (SSE2 on x86-64).
    Portable,
    Avx2,
    Avx512,
}

impl Width {
    /// Whether this machine can run code compiled for `self`.
    pub fn available(self) -> bool {
        match self {
            Width::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Width::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Width::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Width::Portable => "portable",
            Width::Avx2 => "AVX2",
            Width::Avx512 => "AVX-512",
        }
    }
}

thread_local! {
    static OVERRIDE: std::cell::Cell<Option<Width>> = const { std::cell::Cell::new(None) };
}

/// The process-wide choice set by [`set_default`]: 0 unset (the widest available), else
/// 1 + the index of the width in [`Width::ALL`].
static DEFAULT: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Use `width` for the hot loops of every thread (the binary sets it from `ILIRL_SIMD`); a
/// width the machine lacks runs the portable build.
pub fn set_default(width: Width) {
    let i = Width::ALL.iter().position(|&w| w == width).unwrap_or(0);
    DEFAULT.store(i as u8 + 1, std::sync::atomic::Ordering::Relaxed);
}

/// The instruction set the hot loops use: the one [`with_width`] set on this thread, else the
/// one [`set_default`] chose, else the widest available.
pub fn width() -> Width {
    OVERRIDE.with(|o| o.get()).unwrap_or_else(|| {
        match DEFAULT.load(std::sync::atomic::Ordering::Relaxed) {
            0 => widest(),
            i => Width::ALL[usize::from(i - 1).min(Width::ALL.len() - 1)],
        }
    })
}

/// Run `f` with the hot loops on this thread compiled for `width` (for benchmarks and tests;
/// a width the machine lacks runs the portable build).
pub fn with_width<T>(width: Width, f: impl FnOnce() -> T) -> T {
    let previous = OVERRIDE.with(|o| o.replace(Some(width)));
    struct Restore(Option<Width>);
    impl Drop for Restore {
        fn drop(&mut self) {
            OVERRIDE.with(|o| o.set(self.0));
        }
    }
    let _restore = Restore(previous);
    f()
}

/// Every width this machine can run, narrowest first.
pub fn available() -> Vec<Width> {
    Width::ALL.into_iter().filter(|w| w.available()).collect()
}

/// The widest instruction set this machine has.
pub fn widest() -> Width {
    [Width::Avx512, Width::Avx2]
        .into_iter()
        .find(|w| w.available())
        .unwrap_or(Width::Portable)
}

/// Why a named instruction set cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WidthError {
    #[error("{name:?} is not an instruction set: use portable, avx2 or avx512")]
    Unknown { name: String },
    #[error("this machine has no {}", width.name())]
    Unavailable { width: Width },
}

impl Width {
    /// Every width, narrowest first.
    pub const ALL: [Width; 3] = [Width::Portable, Width::Avx2, Width::Avx512];

    /// `portable`, `avx2` or `avx512` (any case), checked against this machine.
    pub fn parse(name: &str) -> Result<Width, WidthError> {
        let w = match name.trim().to_ascii_lowercase().as_str() {
            "portable" => Width::Portable,
            "avx2" => Width::Avx2,
            "avx512" | "avx-512" => Width::Avx512,
            other => {
                return Err(WidthError::Unknown {
                    name: other.to_owned(),
                });
            }
        };
        if !w.available() {
            return Err(WidthError::Unavailable { width: w });
        }
        Ok(w)
    }
}

/// Define `fn $name(args)`, which runs the body compiled for the machine's widest vectors, and
/// `fn $with(width, args)`, which runs it compiled for `width` (or the portable build when the
/// machine lacks `width`). Helpers the body calls should be `#[inline(always)]` so that they
/// are compiled with the same features.
macro_rules! multiversion {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident / $with:ident ( $($arg:ident : $ty:ty),* $(,)? ) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            $with($crate::irl::simd::width(), $($arg),*)
        }

        #[allow(dead_code)]
        $vis fn $with(width: $crate::irl::simd::Width, $($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                #[target_feature(enable = "avx512f")]
                fn avx512($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                if width.available() {
                    match width {
                        // SAFETY: the machine has the instruction set (checked just above).
                        $crate::irl::simd::Width::Avx512 => return unsafe { avx512($($arg),*) },
                        // SAFETY: as above.
                        $crate::irl::simd::Width::Avx2 => return unsafe { avx2($($arg),*) },
                        $crate::irl::simd::Width::Portable => {}
                    }
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = width;
            body($($arg),*)
        }
    };
}

pub(crate) use multiversion;
