// Empty: this package exists only to fetch gdnative-sys's godot_headers (see Cargo.toml).
