%YAML:1.
      name: 12892
   40---
cameras:
   -
      name: 12892
   4036L