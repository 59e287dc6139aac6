//! The atoms-bench binary: thin glue over the library. Prints the whole error chain once and
//! exits non-zero: 2 for bad input, 3 for a failed check, 1 for a regression that `compare` or
//! `ab` finds and for anything else.

fn main() {
    let code = match atoms_bench::cli::main() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            atoms_bench::cli::exit_code_for(&err)
        }
    };
    std::process::exit(code);
}
