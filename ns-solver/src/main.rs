fn main() {
    eprintln!("ns-solver: not implemented yet");
    std::process::exit(2);
}
