//! `cargo run --release -p coupling --example exchange -- --cells N [--repeats R]`
//! Prints `exchange_ms:` and `memcpy_ms:` (see `coupling::bench`).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut cells = 7_000_000usize;
    let mut repeats = 10usize;
    let mut i = 0;
    while i < args.len() {
        let val = args
            .get(i + 1)
            .and_then(|v| v.replace('_', "").parse::<usize>().ok());
        match (args[i].as_str(), val) {
            ("--cells", Some(v)) => cells = v,
            ("--repeats", Some(v)) => repeats = v,
            (a, _) => {
                eprintln!("usage: exchange --cells N [--repeats R]  (bad argument {a})");
                std::process::exit(2);
            }
        }
        i += 2;
    }
    match coupling::bench::exchange(cells, repeats) {
        Ok(f) => {
            println!("cells: {}", f.cells);
            println!("bytes_per_exchange: {}", f.bytes);
            println!("repeats: {}", f.repeats);
            println!("exchange_ms: {:.3}", f.exchange_ms);
            println!("exchange_min_ms: {:.3}", f.exchange_min_ms);
            println!("memcpy_ms: {:.3}", f.memcpy_ms);
            println!("ratio: {:.3}", f.exchange_ms / f.memcpy_ms);
        }
        Err(e) => {
            eprintln!("exchange benchmark failed: {e}");
            std::process::exit(1);
        }
    }
}
