// replaced by the flux module's sources
