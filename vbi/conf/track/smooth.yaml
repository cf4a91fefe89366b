type: smooth
