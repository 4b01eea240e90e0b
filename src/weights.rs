//! Frequency weights (thesis 3.33-3.36).
