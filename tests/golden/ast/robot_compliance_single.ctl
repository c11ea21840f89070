robot { compliance 0.32 mm/N }
