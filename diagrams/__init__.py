"""The scenarios, one YAML file per runnable closed-loop diagram (shipped
as package data: `drake_ballbot.diagrams`)."""
