//! Embeds the run-time search path (rpath) of the libpython that pyo3 linked against, so that the
//! `multicruise` binary and this package's tests start without `LD_LIBRARY_PATH` on a machine
//! where `scripts/setup` created `.venv` from that same interpreter (pyenv builds keep libpython
//! under `<prefix>/lib`, which is not on the system loader path).

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
