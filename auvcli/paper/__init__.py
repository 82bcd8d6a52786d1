"""The seed paper: its printed numbers and the checks of reproduced values against them."""
