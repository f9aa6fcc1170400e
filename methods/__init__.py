"""The built-in redundancy-resolution methods, each registered under ``redbench.methods``."""
