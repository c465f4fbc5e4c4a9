"""Imitation methods. An adversarial method is its discriminator; the loop is shared."""
