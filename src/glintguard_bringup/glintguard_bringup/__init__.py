"""Launch files, parameter YAML and the RViz configuration of the glintguard node suite."""
