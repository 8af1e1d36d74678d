"""The paper itself: its published values, its findings, and the reproduced-vs-published comparison."""
