// replaced by the dem module's sources
