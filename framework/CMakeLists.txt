# engine: filled in below
