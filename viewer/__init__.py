"""Browser-side files of the replay (HTML template, harness script); see README.md here."""
