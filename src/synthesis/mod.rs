//! Control-law synthesis (thesis chapter 3): one module per law.
