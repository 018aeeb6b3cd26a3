//! The `granresp` command line (thin: parse, call the library, print).

mod cli;

fn main() {
    if let Err(e) = cli::run() {
        // One line naming what is wrong; the chain is folded into it.
        let msg = format!("{e:#}").replace('\n', " ");
        eprintln!("granresp: error: {msg}");
        std::process::exit(2);
    }
}
