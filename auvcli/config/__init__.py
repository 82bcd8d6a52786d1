"""Configuration: strict TOML readers that turn files into frozen, validated objects."""
