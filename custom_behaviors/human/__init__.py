"""`--teacher human`: a person scores the robot's episodes on a local web page.

teacher.py is the teacher (registered as `human`); server.py the page's HTTP server; state.py
what the page shows and the rules an answer must pass; render.py the episodes' videos, drawn
from the stored joint positions off the training path; references.py the 4 scored episodes
shown beside each one; progress.py the run's figures; page/ the HTML, CSS and JavaScript.
"""
