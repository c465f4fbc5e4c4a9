"""What the CLI's commands do, one workflow per module; the library below them stays quiet."""
