//! Which vector instructions the fixed-size kernel may use, decided once at construction.
//!
//! The kernel's loops are written once, plainly, and compiled several times: as portable code
//! and, on x86-64, inside functions that enable AVX2 + FMA or AVX-512 + FMA so that the
//! compiler widens the same loops and the dense layers use fused multiply-adds
//! (the private `mac` module). Each level runs a fixed sequence of operations and so is deterministic;
//! the fused levels differ from the portable one in the last bits of the Q-values.
//!
//! An [`Isa`] other than [`Isa::portable`] can only come from [`Isa::detect`], which is what
//! makes calling the wider code sound.

/// The instruction level the kernel runs at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Isa(pub(crate) Level);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// Plain code, any CPU.
    pub const fn portable() -> Isa {
        Isa(Level::Portable)
    }

    /// The widest level this CPU supports: detected at run time with `std`, or taken from the
    /// compile-time target features (`-C target-feature` / `-C target-cpu`) without it.
    pub fn detect() -> Isa {
        #[cfg(all(target_arch = "x86_64", feature = "std"))]
        {
            let fma = std::is_x86_feature_detected!("fma");
            let avx2 = std::is_x86_feature_detected!("avx2");
            if fma && avx2 && std::is_x86_feature_detected!("avx512f") {
                return Isa(Level::Avx512);
            }
            if fma && avx2 {
                return Isa(Level::Avx2);
            }
        }
        #[cfg(all(target_arch = "x86_64", not(feature = "std")))]
        {
            if cfg!(all(
                target_feature = "avx512f",
                target_feature = "avx2",
                target_feature = "fma"
            )) {
                return Isa(Level::Avx512);
            }
            if cfg!(all(target_feature = "avx2", target_feature = "fma")) {
                return Isa(Level::Avx2);
            }
        }
        Isa(Level::Portable)
    }

    /// The level's name, for reports.
    pub const fn name(self) -> &'static str {
        match self.0 {
            Level::Portable => "portable",
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => "avx512",
        }
    }
}
