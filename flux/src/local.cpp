// to be written (owner: laws helper)
