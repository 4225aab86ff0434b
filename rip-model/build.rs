//! `cfg(rip_avx512)` where the compiler has the AVX-512 intrinsics (Rust 1.89 or later): the
//! batch simulator's AVX-512 kernel (`src/plant/x8.rs`) is compiled only then, so the crate still
//! builds with its minimum supported Rust.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(rip_avx512)");
    if rustversion::cfg!(since(1.89)) {
        println!("cargo::rustc-cfg=rip_avx512");
    }
}
