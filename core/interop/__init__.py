"""Exchange with other tools' formats: Timor's module databases and tasks."""
