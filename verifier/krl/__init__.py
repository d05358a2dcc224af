"""The KRL language: grammar, AST, parser, syntax errors, program trees and static checks."""
