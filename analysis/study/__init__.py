"""The paper study on any study folder: reduction, the five objectives, statistics, tables, figures and their writers."""
