//! With the `fmpy` feature: embeds the run-time search path (rpath) of the libpython that pyo3
//! linked against, so that this crate's tests start without `LD_LIBRARY_PATH`.

fn main() {
    #[cfg(feature = "fmpy")]
    pyo3_build_config::add_libpython_rpath_link_args();
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
