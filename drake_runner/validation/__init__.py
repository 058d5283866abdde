"""A prediction beside published human gait: measures, pooled references, the table and overlays."""
