import sys
def main(argv=None):
    print("stub", argv or sys.argv[1:])
if __name__ == "__main__":
    main()
