//! Scene motion models and seeded sensor noise.
