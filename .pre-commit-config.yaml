# Checks run before each commit: `pip install pre-commit && pre-commit install`,
# then `pre-commit run --all-files` for the whole tree. Local hooks: ruff is
# installed once from PyPI at the pinned version; the Rust hooks use the cargo on
# the path (rustfmt and clippy components).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi]
        require_serial: true
      - id: cargo-fmt
        name: cargo fmt
        entry: cargo fmt --all
        language: system
        types: [rust]
        pass_filenames: false
      - id: cargo-clippy
        name: cargo clippy
        entry: cargo clippy --workspace --all-targets -- -D warnings
        language: system
        types: [rust]
        pass_filenames: false
