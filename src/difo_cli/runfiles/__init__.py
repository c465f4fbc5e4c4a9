"""Run directories: their file format (read without training code), writing them safely, and
stopping a run so that it can continue."""
