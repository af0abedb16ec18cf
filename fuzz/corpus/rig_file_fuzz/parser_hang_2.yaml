%YAML:1.
      n: mae12892
   40---
camera36L