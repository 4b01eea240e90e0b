//! Subspace identification (thesis chapter 2). Filled in by the identification work.
