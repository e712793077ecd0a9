//! The bundled FMUs are reproducible across checkout folders: their binaries carry no symbol
//! table. A local symbol's name ends in `.llvm.<hash>`, and that hash comes from cargo's metadata
//! of the path package, which includes the checkout's path; so an unstripped `vdpt.so` built from
//! the same source in `/a` and `/b` differs in a few hundred bytes, and the FMU's hash, the
//! suite's fingerprints and `merge` across checkouts with it. (Building twice in two folders is
//! the full proof and takes minutes; it was done by hand, see the README's "Beyond one machine".)

use multicruise_tests::workspace_root;
use std::io::Read;

/// Every `binaries/*/*` entry of `fmu`, with its bytes.
fn binaries(fmu: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(fmu)
        .unwrap_or_else(|e| panic!("{}: {e} (run scripts/package-fmu --all)", fmu.display()));
    let mut zip = zip::ZipArchive::new(file).expect("an FMU is a zip");
    let mut out = Vec::new();
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).expect("zip entry");
        if entry.name().starts_with("binaries/") && entry.is_file() {
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).expect("read entry");
            out.push((entry.name().to_owned(), bytes));
        }
    }
    out
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// Whether `bytes` hold a name like `anon.<crate hash>.16.llvm.17429444927154690412` (the
/// demangler's own `.llvm.` string, without digits after it, is fine).
fn has_llvm_hash_suffix(bytes: &[u8]) -> bool {
    bytes
        .windows(7)
        .any(|w| &w[..6] == b".llvm." && w[6].is_ascii_digit())
}

#[test]
fn the_bundled_fmu_binaries_carry_no_path_dependent_symbol_names() {
    for name in ["vdpt", "vdpt_suv", "vdpt_fmi3", "vdpt_suv_fmi3"] {
        let fmu = workspace_root().join(format!("target/fmu/{name}.fmu"));
        let bins = binaries(&fmu);
        assert!(!bins.is_empty(), "{}: no binaries/ entry", fmu.display());
        for (entry, bytes) in bins {
            assert!(
                !contains(&bytes, b".symtab"),
                "{name}.fmu:{entry} has a symbol table (strip it: the release profile's \
                 package override `strip = \"symbols\"`)"
            );
            assert!(
                !has_llvm_hash_suffix(&bytes),
                "{name}.fmu:{entry} names a local symbol by its path-dependent hash"
            );
        }
    }
}
