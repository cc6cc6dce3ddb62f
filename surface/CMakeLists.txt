# surface decoder: S5
