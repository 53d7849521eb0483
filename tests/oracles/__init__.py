"""The tests' independent CPU oracles now live in `chiaroscuro.reference` (so that the gallery can show
the error each card measures with the same functions); these modules re-export them."""
