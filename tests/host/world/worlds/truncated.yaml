# A world cut short after its first bytes: the document is a bare word.
nam
