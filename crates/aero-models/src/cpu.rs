//! What the processor offers beyond the baseline the library is compiled for (x86-64: SSE2),
//! for the few hot kernels compiled a second time with more. Decided at run time, once per
//! instance: the binary still runs on every x86-64.

/// AVX: the same IEEE operations as SSE2 in three-operand (VEX) form, so that a kernel needs no
/// register copies to keep its operands. No FMA: Rust never fuses a multiply and an add on its
/// own, so a kernel compiled with AVX computes the same bits as without (tested per kernel).
pub fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // Checks the OS's support (XSAVE of the YMM state) as well as CPUID's bit.
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
