fn main() {
    eprintln!("md-solver: not implemented yet");
    std::process::exit(2);
}
