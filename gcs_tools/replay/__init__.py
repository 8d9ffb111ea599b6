"""Reading run folders back: tlogs, the flight's time series, replay through the cores."""
