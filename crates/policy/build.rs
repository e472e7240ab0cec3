//! The tests of this crate run without `LD_LIBRARY_PATH`: libtorch's directory, which
//! torch-sys's build script reports, becomes an rpath.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if let Ok(lib) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{lib}");
    }
}
