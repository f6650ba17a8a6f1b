error("a gear that raises")
